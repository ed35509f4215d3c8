/* Linker script of the Cortex-M images for QEMU's mps2-an386 (Cortex-M4F on the Arm MPS2
 * board, the AN386 FPGA image; also fits mps2-an385 and mps2-an500, whose maps share it):
 *
 *   0x00000000  ZBT SSRAM1, 4 MiB  -> FLASH: vector table, code, constants, .data load image
 *   0x20000000  ZBT SSRAM2/3, 4 MiB -> RAM: .data, .bss, stack
 *
 * The stack size is fixed here (SWARM_STACK_SIZE below); the image measures its high-water
 * mark (hal/cortex_m/startup.hpp). No heap section: nothing may allocate. */

SWARM_STACK_SIZE = 16K;

MEMORY
{
  FLASH (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(Reset_Handler)
/* Kept even though nothing refers to them from code. */
EXTERN(Reset_Handler swarm_vector_table)

SECTIONS
{
  .isr_vector ORIGIN(FLASH) :
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text :
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    . = ALIGN(4);
  } > FLASH

  /* Unwind tables of library code (the image itself builds with -fno-exceptions). */
  .ARM.exidx :
  {
    *(.ARM.exidx .ARM.exidx.* .gnu.linkonce.armexidx.*)
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    swarm_init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    swarm_init_array_end = .;
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    swarm_data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    swarm_data_end = .;
  } > RAM AT > FLASH
  swarm_data_load = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    swarm_bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    swarm_bss_end = .;
  } > RAM

  .stack (NOLOAD) :
  {
    . = ALIGN(8);
    swarm_stack_bottom = .;
    . += SWARM_STACK_SIZE;
    . = ALIGN(8);
    swarm_stack_top = .;
  } > RAM

  /* Destructors of static objects never run on a device that is switched off. */
  /DISCARD/ :
  {
    *(.fini_array .fini_array.*)
  }
}
