/* QEMU mps2-an386 (AN386: Cortex-M4 with FPU): 4 MiB code memory at 0x0, 4 MiB SRAM at
   0x2000_0000. The regions are the emulated board's; the budgets the image must meet
   (flash <= 32 KiB, RAM <= 8 KiB, stack <= 2 KiB) are checked by `cargo xtask firmware`
   against budgets.toml, not by the linker. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
