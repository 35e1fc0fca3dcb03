/* QEMU mps2-an386 (Cortex-M4 + FPU): code runs from ZBT SSRAM1 at 0x0000_0000 (4 MiB,
   QEMU always maps it there) and data lives in ZBT SSRAM2/3 at 0x2000_0000 (4 MiB).
   We use a part of each. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 512K
  RAM   : ORIGIN = 0x20000000, LENGTH = 256K
}
