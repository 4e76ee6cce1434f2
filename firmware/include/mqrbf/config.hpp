#pragma once
// What this firmware build evaluates, fixed at compile time, in the manner of a Pigweed
// module's configuration: the defaults below, overridden with -D for every translation
// unit of one build. A controller knows its kernel and number format when it is built,
// so that its image carries only the evaluator it runs: the Cortex-M4F example with
// every kernel in float, q10.21 and q31.32 is about 30 times the size of the example
// with the multiquadric in float alone (firmware/examples/CMakeLists.txt builds both).
//
//   MQRBF_CONFIG_KERNELS         bit k set: KernelType k compiled in (1 mq, 2 ga, 4 imq, 8 iq)
//   MQRBF_CONFIG_SCALAR_FORMATS  bit f set: ScalarFormat f compiled in (2 f64, 4 f32, 8 q32, 16 q64)
//
// Default: everything, as the host tools and tests need. CMake sets both for a library
// (firmware/CMakeLists.txt, mqrbf_firmware_config_definitions) as a PUBLIC definition,
// so that the parser (compiled once, in the library) and the evaluator (a template,
// compiled where it is used) always agree.
//
// A valid blob whose kernel or number format is left out is refused by parse_blob
// (kernel_not_compiled_in, format_not_compiled_in), and Evaluator::init refuses a view
// of a kernel left out (kernel_not_compiled_in): never evaluated with code for another
// kernel. Evaluator<Scalar> of a format left out does not compile.

#ifndef MQRBF_CONFIG_KERNELS
#define MQRBF_CONFIG_KERNELS 0xF
#endif

#ifndef MQRBF_CONFIG_SCALAR_FORMATS
#define MQRBF_CONFIG_SCALAR_FORMATS 0x1E
#endif

namespace mqrbf::config {

inline constexpr unsigned kKernels = MQRBF_CONFIG_KERNELS;
inline constexpr unsigned kScalarFormats = MQRBF_CONFIG_SCALAR_FORMATS;

static_assert(kKernels != 0 && (kKernels & ~0xFu) == 0, "MQRBF_CONFIG_KERNELS: bits 0-3, at least one kernel");
static_assert(kScalarFormats != 0 && (kScalarFormats & ~0x1Eu) == 0,
              "MQRBF_CONFIG_SCALAR_FORMATS: bits 1-4, at least one number format");

}  // namespace mqrbf::config
