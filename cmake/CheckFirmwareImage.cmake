# Fails if a linked image contains anything the firmware rules forbid (heap,
# operator new/delete, C++ exception machinery), then prints its section sizes.
#
#   cmake -DIMAGE=app.elf -DNM=arm-none-eabi-nm [-DSIZE=arm-none-eabi-size] [-DFORBIDDEN=regex]
#         -P CheckFirmwareImage.cmake
#
# FORBIDDEN: one more pattern (on mangled names), for an image configured without some
# code (firmware/examples: the mq/float image must carry no other kernel or format).
#
# Both defined and undefined symbols count: a static image defines what it links, a
# dynamically linked one (the negative test runs this on a host program) refers to it.
foreach(required IMAGE NM)
  if(NOT DEFINED ${required})
    message(FATAL_ERROR "CheckFirmwareImage: pass -D${required}=…")
  endif()
endforeach()

execute_process(COMMAND "${NM}" "${IMAGE}" RESULT_VARIABLE nm_status OUTPUT_VARIABLE symbols ERROR_VARIABLE nm_error)
if(NOT nm_status EQUAL 0)
  message(FATAL_ERROR "${IMAGE}: ${NM} failed: ${nm_error}")
endif()

# The heap (newlib's reentrant _malloc_r and friends too), operator new/delete in
# every variant (_Znwj/_Znaj on 32-bit targets, _Znwm/_Znam on 64-bit, with nothrow
# or alignment suffixes), and anything of the C++ ABI's exception and unwinding support.
set(forbidden_patterns
  "^_?(malloc|calloc|realloc|free|memalign|aligned_alloc|posix_memalign|sbrk)$"
  "^_(malloc|calloc|realloc|free|memalign|sbrk)_r$"
  "^_Z(nw|na|dl|da)"
  "^__cxa_"
  "^__gxx_personality"
  "^_Unwind_"
  "^__aeabi_unwind_cpp_pr")
if(DEFINED FORBIDDEN AND NOT FORBIDDEN STREQUAL "")
  list(APPEND forbidden_patterns "${FORBIDDEN}")
endif()

string(REPLACE "\n" ";" lines "${symbols}")
set(found "")
foreach(line IN LISTS lines)
  # "00001234 T name" or "         U name@GLIBC_2.2.5"
  if(NOT line MATCHES "([A-Za-z]) ([^ ]+)$")
    continue()
  endif()
  string(REGEX REPLACE "@.*$" "" name "${CMAKE_MATCH_2}")
  foreach(pattern IN LISTS forbidden_patterns)
    if(name MATCHES "${pattern}")
      list(APPEND found "${name}")
      break()
    endif()
  endforeach()
endforeach()

if(found)
  list(REMOVE_DUPLICATES found)
  list(SORT found)
  list(JOIN found " " found_text)
  message(FATAL_ERROR "${IMAGE} links forbidden symbols: ${found_text}")
endif()
message(STATUS "${IMAGE}: no heap, operator new/delete or exception symbols")

if(DEFINED SIZE)
  execute_process(COMMAND "${SIZE}" --format=berkeley "${IMAGE}" RESULT_VARIABLE size_status
                  OUTPUT_VARIABLE sizes ERROR_VARIABLE size_error)
  if(NOT size_status EQUAL 0)
    message(FATAL_ERROR "${IMAGE}: ${SIZE} failed: ${size_error}")
  endif()
  string(REGEX REPLACE "\n+$" "" sizes "${sizes}")
  message(STATUS "Section sizes in bytes (text = code + read-only data):\n${sizes}")
endif()
