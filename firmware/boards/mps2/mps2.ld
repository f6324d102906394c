/* Linker script for QEMU's MPS2 machines mps2-an500 (Cortex-M7, FPv5-D16) and mps2-an385
 * (Cortex-M3, no FPU).
 *
 * Memory map (QEMU hw/arm/mps2.c; `info mtree` of QEMU 7.2 shows it for both machines): 4 MiB of
 * ZBT SSRAM1 at 0x00000000, the code memory where the CPU fetches its vector table at reset
 * (VTOR = 0), and 4 MiB of ZBT SSRAM2&3 at 0x20000000. The two boards differ only in memory this
 * script does not use (the AN385's 16 KiB block RAM at 0x01000000; PSRAM at 0x21000000 on the
 * AN385, 0x60000000 on the AN500), so one script serves both.
 *
 * RAM layout, low to high: .data, .bss, .stack. The stack grows down towards .bss; the start-up
 * code paints it (startup.cpp) so stack_watermark.hpp can tell how deep it ever went. A stack
 * overflow would run into .bss silently (QEMU maps RAM below 0x20000000 as well, so putting the
 * stack first would not make an overflow fault either); the watermark reaching the stack size is
 * the sign of it.
 *
 * No heap. The firmware allocates nothing, so no heap region is defined: no __heap_start, no
 * `end` / `_end`. newlib-nosys's _sbrk starts the heap at `end` and grows it with no limit check;
 * leaving `end` undefined turns any code that pulls malloc (and so _sbrk) into a link error
 * ("undefined reference to `end'") instead of a heap that silently grows into the stack. That is
 * the safest choice; the <name>.no_heap test (no_heap_check.cmake) checks the linked image too.
 */

ENTRY(vforce_reset_handler)

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

/* The initial stack. Override with -Wl,--defsym=__vforce_stack_size=<bytes> (a multiple of 8). */
__vforce_stack_size = DEFINED(__vforce_stack_size) ? __vforce_stack_size : 32K;

SECTIONS
{
  /* The vector table must be first: the core reads the initial SP from 0x0 and the reset vector
   * from 0x4. KEEP, because nothing references it and --gc-sections would drop it. */
  .vectors ORIGIN(FLASH) :
  {
    KEEP(*(.vectors))
  } > FLASH

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
  } > FLASH

  /* Large embedded test data (recorded runs), in its own output section so that a size report
   * (arm-none-eabi-size -A) tells the firmware's own flash use (.vectors + .text + .rodata +
   * .ARM.* + .init_array + .data's load image) from the data it carries. It comes before .rodata
   * in this script on purpose: GNU ld gives an input section to the first output section whose
   * pattern matches, and .rodata's `.rodata.*` would otherwise claim `.rodata.vforce_recording*`
   * (which is what -fdata-sections names a const object called vforce_recording_...). KEEP:
   * a test may reach its recording only through a pointer table the linker cannot see through. */
  .recording : ALIGN(8)
  {
    __vforce_recording_start = .;
    KEEP(*(.rodata.vforce_recording* .vforce_recording*))
    . = ALIGN(8);
    __vforce_recording_end = .;
  } > FLASH

  .rodata : ALIGN(8)
  {
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(8);
  } > FLASH

  /* Unwind tables: the firmware has no exceptions, but libgcc / newlib objects may carry them. */
  .ARM.extab :
  {
    *(.ARM.extab* .gnu.linkonce.armextab.*)
  } > FLASH

  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  /* Static constructors, run by the reset handler (there is no crt0: -nostartfiles). KEEP: only
   * the start/end symbols reference them. */
  .preinit_array : ALIGN(4)
  {
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
  } > FLASH

  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT_BY_INIT_PRIORITY(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  /* Never run (main's return ends the program by semihosting), kept only so that a library that
   * names the symbols links. */
  .fini_array : ALIGN(4)
  {
    __fini_array_start = .;
    KEEP(*(SORT_BY_INIT_PRIORITY(.fini_array.*)))
    KEEP(*(.fini_array))
    __fini_array_end = .;
  } > FLASH

  /* Initialised data: runs from RAM (VMA), stored in flash (LMA); the reset handler copies
   * [__vforce_data_start, __vforce_data_end) from __vforce_data_load. */
  .data : ALIGN(8)
  {
    __vforce_data_start = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(8);
    __vforce_data_end = .;
  } > RAM AT> FLASH
  __vforce_data_load = LOADADDR(.data);

  /* Zero-initialised data, cleared by the reset handler. */
  .bss (NOLOAD) : ALIGN(8)
  {
    __vforce_bss_start = .;
    *(.bss .bss.* .gnu.linkonce.b.*)
    *(COMMON)
    . = ALIGN(8);
    __vforce_bss_end = .;
  } > RAM

  /* The one stack (MSP; no threads). 8-byte aligned as AAPCS requires at public interfaces. */
  .stack (NOLOAD) : ALIGN(8)
  {
    __vforce_stack_bottom = .;
    . += __vforce_stack_size;
    . = ALIGN(8);
    __vforce_stack_top = .;
  } > RAM

  /* Debug and attribute sections keep their default (non-allocated) placement. */
  .ARM.attributes 0 : { KEEP(*(.ARM.attributes)) }
}
