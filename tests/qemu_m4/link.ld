/* SPDX-License-Identifier: MIT */
/* The STM32F405 of QEMU's netduinoplus2 as the harness uses it: 1 MiB of flash at 0x08000000
 * (aliased at 0, where the core reads its vector table at reset) and the 128 KiB of SRAM; the
 * chip's other 64 KiB, the core-coupled memory, stay unused. */
MEMORY
{
  FLASH (rx) : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 128K
}

ENTRY(nasrl_reset)
_estack = ORIGIN(RAM) + LENGTH(RAM);

SECTIONS
{
  .isr_vector : { KEEP(*(.isr_vector)) } > FLASH
  .text : { *(.text*) *(.rodata*) } > FLASH
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) _edata = .; } > RAM AT > FLASH
  .bss (NOLOAD) : { _sbss = .; *(.bss*) *(COMMON) _ebss = .; } > RAM
}
