/* QEMU mps2-an386 (Cortex-M4F): 4 MB SSRAM1 as flash at 0, SSRAM2/3 at 0x20000000.
   The upper 2 MB of the data RAM (0x20200000..) is left free for the vector file, which the
   runner loads there. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 2M
}
