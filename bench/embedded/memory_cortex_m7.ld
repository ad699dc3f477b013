/* Cortex-M7 with double-precision FPU, sized like an STM32H743: 2 MB flash, 128 KB DTCM. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 2048K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
INCLUDE cortex_m.ld
