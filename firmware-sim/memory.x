/* QEMU mps2-an386 (Cortex-M4F): 4 MB SSRAM1 as flash at 0, 4 MB SSRAM2/3 at 0x20000000 for data.
   The vector file is loaded into the board's 16 MB PSRAM at 0x21000000 by the runner. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
