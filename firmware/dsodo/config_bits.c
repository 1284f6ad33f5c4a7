/*
 * dsPIC30F3013 configuration words. Compiled only by the XC16 build (rules.mk, target
 * xc16-dsodo): the host build has no configuration memory.
 */
#if !defined(__XC16__)
#error "config_bits.c belongs to the XC16 build only"
#endif

#include <xc.h>

/* The 7.3728 MHz crystal with the x16 PLL: Fcy = 29.4912 MHz, the UART's 57600 baud exact. */
#pragma config FPR = XT_PLL16
#pragma config FOS = PRI
#pragma config FCKSMEN = CSW_FSCM_OFF

/* Watchdog on: 2 ms nominal x 8 x 2 = 32 ms. The 1 ms TMR1 interrupt clears it (seed), but
 * only after the main loop has checked in (timebase.c; docs/dsodo.md "Watchdog"), so a hung
 * main loop lets it expire, as do a dead timebase and an interrupt storm. */
#pragma config WDT = WDT_ON
#pragma config FWPSA = WDTPSA_8
#pragma config FWPSB = WDTPSB_2

/* Brown-out reset at 4.2 V, 64 ms power-up timer (the motor controllers boot meanwhile). */
#pragma config FPWRT = PWRT_64
#pragma config BODENV = BORV42
#pragma config BOREN = PBOR_ON
#pragma config MCLRE = MCLR_EN

#pragma config GWRP = GWRP_OFF
#pragma config GCP = CODE_PROT_OFF
/* PGD/PGC are the I2C pins on this board (SCL/SDA, seed Table 2): debug over EMUD2/EMUC2. */
#pragma config ICS = ICS_PGD2
