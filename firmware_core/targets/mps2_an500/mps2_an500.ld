/* Memory map of the ARM MPS2+ AN500 board (Cortex-M7) as QEMU's mps2-an500 models it.
 * ZBT SSRAM1 at 0 plays the flash (QEMU loads the whole ELF into RAM, so writes to "flash"
 * would not fault: firmware never writes there). SSRAM2/3 at 0x20000000 is the RAM; PSRAM
 * holds large optional buffers (a replay buffer, say) in sections named .psram. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
  PSRAM (rw)  : ORIGIN = 0x60000000, LENGTH = 16M
}

/* Stack reserved at the top of RAM; the budget test compares the worst call chain with it. */
__stack_size = 64K;
/* No-access MPU guard right below the stack (stack_guard.h): a power of two, at least the
 * largest stack frame budgets.txt allows (max_stack_frame_bytes), so no frame can step over
 * it into .bss. It takes RAM from .bss, not from the stack. */
__stack_guard_size = 4K;

ENTRY(Reset_Handler)

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH

  .text :
  {
    *(.text*)
    KEEP(*(.init)) KEEP(*(.fini))
  } > FLASH

  .rodata : { . = ALIGN(8); *(.rodata*) . = ALIGN(8); } > FLASH

  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array))
    __init_array_end = .;
    __preinit_array_start = .; __preinit_array_end = .;
    __fini_array_start = .; __fini_array_end = .;
  } > FLASH

  .data : ALIGN(8)
  {
    __data_start = .;
    *(.data*)
    . = ALIGN(8);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(8)
  {
    __bss_start = .;
    *(.bss*) *(COMMON)
    . = ALIGN(8);
    __bss_end = .;
  } > RAM

  .psram (NOLOAD) : ALIGN(64) { *(.psram*) } > PSRAM

  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - __stack_size;
  __stack_guard_start = __stack_limit - __stack_guard_size;
  ASSERT(__bss_end <= __stack_guard_start, "RAM overflow: .data + .bss leave no room for the stack and its guard")
  ASSERT(__stack_guard_start % __stack_guard_size == 0, "the MPU needs the stack guard aligned to its size")
  end = __bss_end;  /* newlib wants the symbol; our _sbrk never hands out memory */
}
