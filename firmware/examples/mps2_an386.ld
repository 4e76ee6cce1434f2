/* Memory map of qemu-system-arm -M mps2-an386 (a Cortex-M4 FPGA image), as the
 * firmware example sees it. The first half of FLASH holds the program; the second
 * half is where a trajectory blob is flashed (qemu loads it there with
 * -device loader, see cmake/RunOnQemu.cmake) and read in place.
 *
 * Section layout follows the GNU Arm Embedded example gcc.ld: vectors first, code
 * and read-only data in FLASH, .data copied from FLASH to RAM and .bss cleared by
 * Reset_Handler (startup.cpp), the stack at the top of RAM. No heap: nothing in
 * the firmware allocates, and cmake/CheckFirmwareImage.cmake fails the build if
 * anything links malloc. */
MEMORY
{
  FLASH (rx)       : ORIGIN = 0x00000000, LENGTH = 2M
  TRAJECTORY (r)   : ORIGIN = 0x00200000, LENGTH = 2M
  RAM (rwx)        : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)

/* The blob region starts with a little-endian uint32 byte count; the blob itself
 * follows at the next 16-byte boundary. */
__trajectory_region_start = ORIGIN(TRAJECTORY);
__trajectory_region_end = ORIGIN(TRAJECTORY) + LENGTH(TRAJECTORY);

STACK_SIZE = 16K;

SECTIONS
{
  .text :
  {
    KEEP(*(.isr_vector))
    *(.text*)
    KEEP(*(.init))
    KEEP(*(.fini))
    *(.rodata*)
    KEEP(*(.eh_frame*))
  } > FLASH

  /* Unwind tables: empty with -fno-exceptions, kept so that a stray one shows in
   * the size report instead of breaking the link. */
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  __exidx_start = .;
  .ARM.exidx : { *(.ARM.exidx* .gnu.linkonce.armexidx.*) } > FLASH
  __exidx_end = .;

  . = ALIGN(4);
  __etext = .;

  .data : AT (__etext)
  {
    . = ALIGN(4);
    __data_start__ = .;
    *(.data*)
    . = ALIGN(4);
    PROVIDE_HIDDEN(__preinit_array_start = .);
    KEEP(*(.preinit_array))
    PROVIDE_HIDDEN(__preinit_array_end = .);
    . = ALIGN(4);
    PROVIDE_HIDDEN(__init_array_start = .);
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    PROVIDE_HIDDEN(__init_array_end = .);
    . = ALIGN(4);
    PROVIDE_HIDDEN(__fini_array_start = .);
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    PROVIDE_HIDDEN(__fini_array_end = .);
    . = ALIGN(4);
    __data_end__ = .;
  } > RAM

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM

  /* newlib's sbrk starts the (unused) heap at `end`; an empty heap keeps it honest. */
  __end__ = .;
  PROVIDE(end = .);
  __HeapLimit = .;

  __StackTop = ORIGIN(RAM) + LENGTH(RAM);
  __StackLimit = __StackTop - STACK_SIZE;
  PROVIDE(__stack = __StackTop);
  ASSERT(__StackLimit >= __HeapLimit, "RAM overflowed into the stack")
}
