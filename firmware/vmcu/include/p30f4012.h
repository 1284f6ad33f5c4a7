/* GENERATED from firmware/vmcu/devices/p30f4012.sfr by firmware/vmcu/tools/gen_device.py: do not edit. */
/*
 * The dsPIC30F4012 as the firmware sees it on the virtual dsPIC30F: XC16's SFR names
 * and bit fields. Each name is a word of the SFR file, plain memory as on the chip;
 * the vmcu sees every access to it through the firmware's points
 * (firmware/vmcu/include/vmcu_sfr.h, docs/vmcu.md).
 */
#ifndef VMCU_P30F4012_H
#define VMCU_P30F4012_H

#ifndef __dsPIC30F4012__
#error "p30f4012.h needs -D__dsPIC30F4012__"
#endif

#include "vmcu_sfr.h"

/* SR at 0x0042, reset 0x0000 */
typedef struct tagSRBITS {
    union {
        struct {
            uint16_t C:1;
            uint16_t Z:1;
            uint16_t OV:1;
            uint16_t N:1;
            uint16_t RA:1;
            uint16_t IPL:3;
            uint16_t DC:1;
            uint16_t DA:1;
            uint16_t SAB:1;
            uint16_t OAB:1;
            uint16_t SB:1;
            uint16_t SA:1;
            uint16_t OB:1;
            uint16_t OA:1;
        };
        struct {
            uint16_t :5;
            uint16_t IPL0:1;
            uint16_t IPL1:1;
            uint16_t IPL2:1;
        };
    };
} VMCU_MAY_ALIAS SRBITS;

/* CORCON at 0x0044, reset 0x0020 */
typedef struct tagCORCONBITS {
    union {
        struct {
            uint16_t IF:1;
            uint16_t RND:1;
            uint16_t PSV:1;
            uint16_t IPL3:1;
            uint16_t ACCSAT:1;
            uint16_t SATDW:1;
            uint16_t SATB:1;
            uint16_t SATA:1;
            uint16_t DL:3;
            uint16_t EDT:1;
            uint16_t US:1;
        };
        struct {
            uint16_t :8;
            uint16_t DL0:1;
            uint16_t DL1:1;
            uint16_t DL2:1;
        };
    };
} VMCU_MAY_ALIAS CORCONBITS;

/* DISICNT at 0x0052, reset 0x0000 */

/* INTCON1 at 0x0080, reset 0x0000 */
typedef struct tagINTCON1BITS {
    uint16_t :1;
    uint16_t OSCFAIL:1;
    uint16_t STKERR:1;
    uint16_t ADDRERR:1;
    uint16_t MATHERR:1;
    uint16_t :3;
    uint16_t COVTE:1;
    uint16_t OVBTE:1;
    uint16_t OVATE:1;
    uint16_t :4;
    uint16_t NSTDIS:1;
} VMCU_MAY_ALIAS INTCON1BITS;

/* INTCON2 at 0x0082, reset 0x0000 */
typedef struct tagINTCON2BITS {
    uint16_t INT0EP:1;
    uint16_t INT1EP:1;
    uint16_t INT2EP:1;
    uint16_t :11;
    uint16_t DISI:1;
    uint16_t ALTIVT:1;
} VMCU_MAY_ALIAS INTCON2BITS;

/* IFS0 at 0x0084, reset 0x0000 */
typedef struct tagIFS0BITS {
    uint16_t INT0IF:1;
    uint16_t IC1IF:1;
    uint16_t OC1IF:1;
    uint16_t T1IF:1;
    uint16_t IC2IF:1;
    uint16_t OC2IF:1;
    uint16_t T2IF:1;
    uint16_t T3IF:1;
    uint16_t SPI1IF:1;
    uint16_t U1RXIF:1;
    uint16_t U1TXIF:1;
    uint16_t ADIF:1;
    uint16_t NVMIF:1;
    uint16_t SI2CIF:1;
    uint16_t MI2CIF:1;
    uint16_t CNIF:1;
} VMCU_MAY_ALIAS IFS0BITS;

/* IFS1 at 0x0086, reset 0x0000 */
typedef struct tagIFS1BITS {
    uint16_t INT1IF:1;
    uint16_t IC7IF:1;
    uint16_t IC8IF:1;
    uint16_t :4;
    uint16_t INT2IF:1;
    uint16_t :3;
    uint16_t C1IF:1;
} VMCU_MAY_ALIAS IFS1BITS;

/* IFS2 at 0x0088, reset 0x0000 */
typedef struct tagIFS2BITS {
    uint16_t :7;
    uint16_t PWMIF:1;
    uint16_t QEIIF:1;
    uint16_t :2;
    uint16_t FLTAIF:1;
} VMCU_MAY_ALIAS IFS2BITS;

/* IEC0 at 0x008C, reset 0x0000 */
typedef struct tagIEC0BITS {
    uint16_t INT0IE:1;
    uint16_t IC1IE:1;
    uint16_t OC1IE:1;
    uint16_t T1IE:1;
    uint16_t IC2IE:1;
    uint16_t OC2IE:1;
    uint16_t T2IE:1;
    uint16_t T3IE:1;
    uint16_t SPI1IE:1;
    uint16_t U1RXIE:1;
    uint16_t U1TXIE:1;
    uint16_t ADIE:1;
    uint16_t NVMIE:1;
    uint16_t SI2CIE:1;
    uint16_t MI2CIE:1;
    uint16_t CNIE:1;
} VMCU_MAY_ALIAS IEC0BITS;

/* IEC1 at 0x008E, reset 0x0000 */
typedef struct tagIEC1BITS {
    uint16_t INT1IE:1;
    uint16_t IC7IE:1;
    uint16_t IC8IE:1;
    uint16_t :4;
    uint16_t INT2IE:1;
    uint16_t :3;
    uint16_t C1IE:1;
} VMCU_MAY_ALIAS IEC1BITS;

/* IEC2 at 0x0090, reset 0x0000 */
typedef struct tagIEC2BITS {
    uint16_t :7;
    uint16_t PWMIE:1;
    uint16_t QEIIE:1;
    uint16_t :2;
    uint16_t FLTAIE:1;
} VMCU_MAY_ALIAS IEC2BITS;

/* IPC0 at 0x0094, reset 0x4444 */
typedef struct tagIPC0BITS {
    union {
        struct {
            uint16_t INT0IP:3;
            uint16_t :1;
            uint16_t IC1IP:3;
            uint16_t :1;
            uint16_t OC1IP:3;
            uint16_t :1;
            uint16_t T1IP:3;
        };
        struct {
            uint16_t INT0IP0:1;
            uint16_t INT0IP1:1;
            uint16_t INT0IP2:1;
            uint16_t :1;
            uint16_t IC1IP0:1;
            uint16_t IC1IP1:1;
            uint16_t IC1IP2:1;
            uint16_t :1;
            uint16_t OC1IP0:1;
            uint16_t OC1IP1:1;
            uint16_t OC1IP2:1;
            uint16_t :1;
            uint16_t T1IP0:1;
            uint16_t T1IP1:1;
            uint16_t T1IP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC0BITS;

/* IPC1 at 0x0096, reset 0x4444 */
typedef struct tagIPC1BITS {
    union {
        struct {
            uint16_t IC2IP:3;
            uint16_t :1;
            uint16_t OC2IP:3;
            uint16_t :1;
            uint16_t T2IP:3;
            uint16_t :1;
            uint16_t T3IP:3;
        };
        struct {
            uint16_t IC2IP0:1;
            uint16_t IC2IP1:1;
            uint16_t IC2IP2:1;
            uint16_t :1;
            uint16_t OC2IP0:1;
            uint16_t OC2IP1:1;
            uint16_t OC2IP2:1;
            uint16_t :1;
            uint16_t T2IP0:1;
            uint16_t T2IP1:1;
            uint16_t T2IP2:1;
            uint16_t :1;
            uint16_t T3IP0:1;
            uint16_t T3IP1:1;
            uint16_t T3IP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC1BITS;

/* IPC2 at 0x0098, reset 0x4444 */
typedef struct tagIPC2BITS {
    union {
        struct {
            uint16_t SPI1IP:3;
            uint16_t :1;
            uint16_t U1RXIP:3;
            uint16_t :1;
            uint16_t U1TXIP:3;
            uint16_t :1;
            uint16_t ADIP:3;
        };
        struct {
            uint16_t SPI1IP0:1;
            uint16_t SPI1IP1:1;
            uint16_t SPI1IP2:1;
            uint16_t :1;
            uint16_t U1RXIP0:1;
            uint16_t U1RXIP1:1;
            uint16_t U1RXIP2:1;
            uint16_t :1;
            uint16_t U1TXIP0:1;
            uint16_t U1TXIP1:1;
            uint16_t U1TXIP2:1;
            uint16_t :1;
            uint16_t ADIP0:1;
            uint16_t ADIP1:1;
            uint16_t ADIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC2BITS;

/* IPC3 at 0x009A, reset 0x4444 */
typedef struct tagIPC3BITS {
    union {
        struct {
            uint16_t NVMIP:3;
            uint16_t :1;
            uint16_t SI2CIP:3;
            uint16_t :1;
            uint16_t MI2CIP:3;
            uint16_t :1;
            uint16_t CNIP:3;
        };
        struct {
            uint16_t NVMIP0:1;
            uint16_t NVMIP1:1;
            uint16_t NVMIP2:1;
            uint16_t :1;
            uint16_t SI2CIP0:1;
            uint16_t SI2CIP1:1;
            uint16_t SI2CIP2:1;
            uint16_t :1;
            uint16_t MI2CIP0:1;
            uint16_t MI2CIP1:1;
            uint16_t MI2CIP2:1;
            uint16_t :1;
            uint16_t CNIP0:1;
            uint16_t CNIP1:1;
            uint16_t CNIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC3BITS;

/* IPC4 at 0x009C, reset 0x0444 */
typedef struct tagIPC4BITS {
    union {
        struct {
            uint16_t INT1IP:3;
            uint16_t :1;
            uint16_t IC7IP:3;
            uint16_t :1;
            uint16_t IC8IP:3;
        };
        struct {
            uint16_t INT1IP0:1;
            uint16_t INT1IP1:1;
            uint16_t INT1IP2:1;
            uint16_t :1;
            uint16_t IC7IP0:1;
            uint16_t IC7IP1:1;
            uint16_t IC7IP2:1;
            uint16_t :1;
            uint16_t IC8IP0:1;
            uint16_t IC8IP1:1;
            uint16_t IC8IP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC4BITS;

/* IPC5 at 0x009E, reset 0x4000 */
typedef struct tagIPC5BITS {
    union {
        struct {
            uint16_t :12;
            uint16_t INT2IP:3;
        };
        struct {
            uint16_t :12;
            uint16_t INT2IP0:1;
            uint16_t INT2IP1:1;
            uint16_t INT2IP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC5BITS;

/* IPC6 at 0x00A0, reset 0x4000 */
typedef struct tagIPC6BITS {
    union {
        struct {
            uint16_t :12;
            uint16_t C1IP:3;
        };
        struct {
            uint16_t :12;
            uint16_t C1IP0:1;
            uint16_t C1IP1:1;
            uint16_t C1IP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC6BITS;

/* IPC7 at 0x00A2, reset 0x0000 */

/* IPC8 at 0x00A4, reset 0x0000 */

/* IPC9 at 0x00A6, reset 0x4000 */
typedef struct tagIPC9BITS {
    union {
        struct {
            uint16_t :12;
            uint16_t PWMIP:3;
        };
        struct {
            uint16_t :12;
            uint16_t PWMIP0:1;
            uint16_t PWMIP1:1;
            uint16_t PWMIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC9BITS;

/* IPC10 at 0x00A8, reset 0x4004 */
typedef struct tagIPC10BITS {
    union {
        struct {
            uint16_t QEIIP:3;
            uint16_t :9;
            uint16_t FLTAIP:3;
        };
        struct {
            uint16_t QEIIP0:1;
            uint16_t QEIIP1:1;
            uint16_t QEIIP2:1;
            uint16_t :9;
            uint16_t FLTAIP0:1;
            uint16_t FLTAIP1:1;
            uint16_t FLTAIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC10BITS;

/* IPC11 at 0x00AA, reset 0x0000 */

/* CNEN1 at 0x00C0, reset 0x0000 */
typedef struct tagCNEN1BITS {
    uint16_t CN0IE:1;
    uint16_t CN1IE:1;
    uint16_t CN2IE:1;
    uint16_t CN3IE:1;
    uint16_t CN4IE:1;
    uint16_t CN5IE:1;
    uint16_t CN6IE:1;
    uint16_t CN7IE:1;
} VMCU_MAY_ALIAS CNEN1BITS;

/* CNPU1 at 0x00C4, reset 0x0000 */
typedef struct tagCNPU1BITS {
    uint16_t CN0PUE:1;
    uint16_t CN1PUE:1;
    uint16_t CN2PUE:1;
    uint16_t CN3PUE:1;
    uint16_t CN4PUE:1;
    uint16_t CN5PUE:1;
    uint16_t CN6PUE:1;
    uint16_t CN7PUE:1;
} VMCU_MAY_ALIAS CNPU1BITS;

/* TMR1 at 0x0100, reset 0x0000 */

/* PR1 at 0x0102, reset 0xFFFF */

/* T1CON at 0x0104, reset 0x0000 */
typedef struct tagT1CONBITS {
    union {
        struct {
            uint16_t :1;
            uint16_t TCS:1;
            uint16_t TSYNC:1;
            uint16_t :1;
            uint16_t TCKPS:2;
            uint16_t TGATE:1;
            uint16_t :6;
            uint16_t TSIDL:1;
            uint16_t :1;
            uint16_t TON:1;
        };
        struct {
            uint16_t :4;
            uint16_t TCKPS0:1;
            uint16_t TCKPS1:1;
        };
    };
} VMCU_MAY_ALIAS T1CONBITS;

/* TMR2 at 0x0106, reset 0x0000 */

/* TMR3HLD at 0x0108, reset 0x0000 */

/* TMR3 at 0x010A, reset 0x0000 */

/* PR2 at 0x010C, reset 0xFFFF */

/* PR3 at 0x010E, reset 0xFFFF */

/* T2CON at 0x0110, reset 0x0000 */
typedef struct tagT2CONBITS {
    union {
        struct {
            uint16_t :1;
            uint16_t TCS:1;
            uint16_t :1;
            uint16_t T32:1;
            uint16_t TCKPS:2;
            uint16_t TGATE:1;
            uint16_t :6;
            uint16_t TSIDL:1;
            uint16_t :1;
            uint16_t TON:1;
        };
        struct {
            uint16_t :4;
            uint16_t TCKPS0:1;
            uint16_t TCKPS1:1;
        };
    };
} VMCU_MAY_ALIAS T2CONBITS;

/* T3CON at 0x0112, reset 0x0000 */
typedef struct tagT3CONBITS {
    union {
        struct {
            uint16_t :1;
            uint16_t TCS:1;
            uint16_t :2;
            uint16_t TCKPS:2;
            uint16_t TGATE:1;
            uint16_t :6;
            uint16_t TSIDL:1;
            uint16_t :1;
            uint16_t TON:1;
        };
        struct {
            uint16_t :4;
            uint16_t TCKPS0:1;
            uint16_t TCKPS1:1;
        };
    };
} VMCU_MAY_ALIAS T3CONBITS;

/* QEICON at 0x0122, reset 0x0000 */
typedef struct tagQEICONBITS {
    union {
        struct {
            uint16_t UPDN_SRC:1;
            uint16_t TQCS:1;
            uint16_t POSRES:1;
            uint16_t TQCKPS:2;
            uint16_t TQGATE:1;
            uint16_t PCDOUT:1;
            uint16_t SWPAB:1;
            uint16_t QEIM:3;
            uint16_t UPDN:1;
            uint16_t INDX:1;
            uint16_t QEISIDL:1;
            uint16_t :1;
            uint16_t CNTERR:1;
        };
        struct {
            uint16_t :3;
            uint16_t TQCKPS0:1;
            uint16_t TQCKPS1:1;
            uint16_t :3;
            uint16_t QEIM0:1;
            uint16_t QEIM1:1;
            uint16_t QEIM2:1;
        };
    };
} VMCU_MAY_ALIAS QEICONBITS;

/* DFLTCON at 0x0124, reset 0x0000 */
typedef struct tagDFLTCONBITS {
    union {
        struct {
            uint16_t :4;
            uint16_t QECK:3;
            uint16_t QEOUT:1;
            uint16_t CEID:1;
            uint16_t IMV:2;
        };
        struct {
            uint16_t :4;
            uint16_t QECK0:1;
            uint16_t QECK1:1;
            uint16_t QECK2:1;
            uint16_t :2;
            uint16_t IMV0:1;
            uint16_t IMV1:1;
        };
    };
} VMCU_MAY_ALIAS DFLTCONBITS;

/* POSCNT at 0x0126, reset 0x0000 */

/* MAXCNT at 0x0128, reset 0xFFFF */

/* IC1BUF at 0x0140, reset 0x0000 */

/* IC1CON at 0x0142, reset 0x0000 */
typedef struct tagIC1CONBITS {
    union {
        struct {
            uint16_t ICM:3;
            uint16_t ICBNE:1;
            uint16_t ICOV:1;
            uint16_t ICI:2;
            uint16_t ICTMR:1;
            uint16_t :5;
            uint16_t ICSIDL:1;
        };
        struct {
            uint16_t ICM0:1;
            uint16_t ICM1:1;
            uint16_t ICM2:1;
            uint16_t :2;
            uint16_t ICI0:1;
            uint16_t ICI1:1;
        };
    };
} VMCU_MAY_ALIAS IC1CONBITS;

/* IC2BUF at 0x0144, reset 0x0000 */

/* IC2CON at 0x0146, reset 0x0000 */
typedef struct tagIC2CONBITS {
    union {
        struct {
            uint16_t ICM:3;
            uint16_t ICBNE:1;
            uint16_t ICOV:1;
            uint16_t ICI:2;
            uint16_t ICTMR:1;
            uint16_t :5;
            uint16_t ICSIDL:1;
        };
        struct {
            uint16_t ICM0:1;
            uint16_t ICM1:1;
            uint16_t ICM2:1;
            uint16_t :2;
            uint16_t ICI0:1;
            uint16_t ICI1:1;
        };
    };
} VMCU_MAY_ALIAS IC2CONBITS;

/* IC7BUF at 0x0158, reset 0x0000 */

/* IC7CON at 0x015A, reset 0x0000 */
typedef struct tagIC7CONBITS {
    union {
        struct {
            uint16_t ICM:3;
            uint16_t ICBNE:1;
            uint16_t ICOV:1;
            uint16_t ICI:2;
            uint16_t ICTMR:1;
            uint16_t :5;
            uint16_t ICSIDL:1;
        };
        struct {
            uint16_t ICM0:1;
            uint16_t ICM1:1;
            uint16_t ICM2:1;
            uint16_t :2;
            uint16_t ICI0:1;
            uint16_t ICI1:1;
        };
    };
} VMCU_MAY_ALIAS IC7CONBITS;

/* IC8BUF at 0x015C, reset 0x0000 */

/* IC8CON at 0x015E, reset 0x0000 */
typedef struct tagIC8CONBITS {
    union {
        struct {
            uint16_t ICM:3;
            uint16_t ICBNE:1;
            uint16_t ICOV:1;
            uint16_t ICI:2;
            uint16_t ICTMR:1;
            uint16_t :5;
            uint16_t ICSIDL:1;
        };
        struct {
            uint16_t ICM0:1;
            uint16_t ICM1:1;
            uint16_t ICM2:1;
            uint16_t :2;
            uint16_t ICI0:1;
            uint16_t ICI1:1;
        };
    };
} VMCU_MAY_ALIAS IC8CONBITS;

/* PTCON at 0x01C0, reset 0x0000 */
typedef struct tagPTCONBITS {
    union {
        struct {
            uint16_t PTMOD:2;
            uint16_t PTCKPS:2;
            uint16_t PTOPS:4;
            uint16_t :5;
            uint16_t PTSIDL:1;
            uint16_t :1;
            uint16_t PTEN:1;
        };
        struct {
            uint16_t PTMOD0:1;
            uint16_t PTMOD1:1;
            uint16_t PTCKPS0:1;
            uint16_t PTCKPS1:1;
            uint16_t PTOPS0:1;
            uint16_t PTOPS1:1;
            uint16_t PTOPS2:1;
            uint16_t PTOPS3:1;
        };
    };
} VMCU_MAY_ALIAS PTCONBITS;

/* PTMR at 0x01C2, reset 0x0000 */
typedef struct tagPTMRBITS {
    uint16_t :15;
    uint16_t PTDIR:1;
} VMCU_MAY_ALIAS PTMRBITS;

/* PTPER at 0x01C4, reset 0x7FFF */

/* SEVTCMP at 0x01C6, reset 0x0000 */
typedef struct tagSEVTCMPBITS {
    uint16_t :15;
    uint16_t SEVTDIR:1;
} VMCU_MAY_ALIAS SEVTCMPBITS;

/* PWMCON1 at 0x01C8, reset 0x0000 */
typedef struct tagPWMCON1BITS {
    uint16_t PEN1L:1;
    uint16_t PEN2L:1;
    uint16_t PEN3L:1;
    uint16_t :1;
    uint16_t PEN1H:1;
    uint16_t PEN2H:1;
    uint16_t PEN3H:1;
    uint16_t :1;
    uint16_t PMOD1:1;
    uint16_t PMOD2:1;
    uint16_t PMOD3:1;
} VMCU_MAY_ALIAS PWMCON1BITS;

/* PWMCON2 at 0x01CA, reset 0x0000 */
typedef struct tagPWMCON2BITS {
    union {
        struct {
            uint16_t UDIS:1;
            uint16_t OSYNC:1;
            uint16_t IUE:1;
            uint16_t :5;
            uint16_t SEVOPS:4;
        };
        struct {
            uint16_t :8;
            uint16_t SEVOPS0:1;
            uint16_t SEVOPS1:1;
            uint16_t SEVOPS2:1;
            uint16_t SEVOPS3:1;
        };
    };
} VMCU_MAY_ALIAS PWMCON2BITS;

/* DTCON1 at 0x01CC, reset 0x0000 */
typedef struct tagDTCON1BITS {
    uint16_t DTA:6;
    uint16_t DTAPS:2;
    uint16_t DTB:6;
    uint16_t DTBPS:2;
} VMCU_MAY_ALIAS DTCON1BITS;

/* FLTACON at 0x01D0, reset 0x0000 */
typedef struct tagFLTACONBITS {
    uint16_t FAEN1:1;
    uint16_t FAEN2:1;
    uint16_t FAEN3:1;
    uint16_t :4;
    uint16_t FLTAM:1;
    uint16_t FAOV1L:1;
    uint16_t FAOV1H:1;
    uint16_t FAOV2L:1;
    uint16_t FAOV2H:1;
    uint16_t FAOV3L:1;
    uint16_t FAOV3H:1;
} VMCU_MAY_ALIAS FLTACONBITS;

/* OVDCON at 0x01D4, reset 0xFF00 */
typedef struct tagOVDCONBITS {
    uint16_t POUT1L:1;
    uint16_t POUT1H:1;
    uint16_t POUT2L:1;
    uint16_t POUT2H:1;
    uint16_t POUT3L:1;
    uint16_t POUT3H:1;
    uint16_t :2;
    uint16_t POVD1L:1;
    uint16_t POVD1H:1;
    uint16_t POVD2L:1;
    uint16_t POVD2H:1;
    uint16_t POVD3L:1;
    uint16_t POVD3H:1;
} VMCU_MAY_ALIAS OVDCONBITS;

/* PDC1 at 0x01D6, reset 0x0000 */

/* PDC2 at 0x01D8, reset 0x0000 */

/* PDC3 at 0x01DA, reset 0x0000 */

/* U1MODE at 0x020C, reset 0x0000 */
typedef struct tagU1MODEBITS {
    union {
        struct {
            uint16_t STSEL:1;
            uint16_t PDSEL:2;
            uint16_t :2;
            uint16_t ABAUD:1;
            uint16_t LPBACK:1;
            uint16_t WAKE:1;
            uint16_t :2;
            uint16_t ALTIO:1;
            uint16_t :2;
            uint16_t USIDL:1;
            uint16_t :1;
            uint16_t UARTEN:1;
        };
        struct {
            uint16_t :1;
            uint16_t PDSEL0:1;
            uint16_t PDSEL1:1;
        };
    };
} VMCU_MAY_ALIAS U1MODEBITS;

/* U1STA at 0x020E, reset 0x0110 */
typedef struct tagU1STABITS {
    union {
        struct {
            uint16_t URXDA:1;
            uint16_t OERR:1;
            uint16_t FERR:1;
            uint16_t PERR:1;
            uint16_t RIDLE:1;
            uint16_t ADDEN:1;
            uint16_t URXISEL:2;
            uint16_t TRMT:1;
            uint16_t UTXBF:1;
            uint16_t UTXEN:1;
            uint16_t UTXBRK:1;
            uint16_t :3;
            uint16_t UTXISEL:1;
        };
        struct {
            uint16_t :6;
            uint16_t URXISEL0:1;
            uint16_t URXISEL1:1;
        };
    };
} VMCU_MAY_ALIAS U1STABITS;

/* U1TXREG at 0x0210, reset 0x0000 */
typedef struct tagU1TXREGBITS {
    union {
        struct {
            uint16_t UTXREG0:1;
            uint16_t UTXREG1:1;
            uint16_t UTXREG2:1;
            uint16_t UTXREG3:1;
            uint16_t UTXREG4:1;
            uint16_t UTXREG5:1;
            uint16_t UTXREG6:1;
            uint16_t UTXREG7:1;
            uint16_t UTXREG8:1;
        };
        struct {
            uint16_t :8;
            uint16_t UTX8:1;
        };
    };
} VMCU_MAY_ALIAS U1TXREGBITS;

/* U1RXREG at 0x0212, reset 0x0000 */
typedef struct tagU1RXREGBITS {
    union {
        struct {
            uint16_t URXREG0:1;
            uint16_t URXREG1:1;
            uint16_t URXREG2:1;
            uint16_t URXREG3:1;
            uint16_t URXREG4:1;
            uint16_t URXREG5:1;
            uint16_t URXREG6:1;
            uint16_t URXREG7:1;
            uint16_t URXREG8:1;
        };
        struct {
            uint16_t :8;
            uint16_t URX8:1;
        };
    };
} VMCU_MAY_ALIAS U1RXREGBITS;

/* U1BRG at 0x0214, reset 0x0000 */

/* ADCBUF0 at 0x0280, reset 0x0000 */

/* ADCBUF1 at 0x0282, reset 0x0000 */

/* ADCBUF2 at 0x0284, reset 0x0000 */

/* ADCBUF3 at 0x0286, reset 0x0000 */

/* ADCBUF4 at 0x0288, reset 0x0000 */

/* ADCBUF5 at 0x028A, reset 0x0000 */

/* ADCBUF6 at 0x028C, reset 0x0000 */

/* ADCBUF7 at 0x028E, reset 0x0000 */

/* ADCBUF8 at 0x0290, reset 0x0000 */

/* ADCBUF9 at 0x0292, reset 0x0000 */

/* ADCBUFA at 0x0294, reset 0x0000 */

/* ADCBUFB at 0x0296, reset 0x0000 */

/* ADCBUFC at 0x0298, reset 0x0000 */

/* ADCBUFD at 0x029A, reset 0x0000 */

/* ADCBUFE at 0x029C, reset 0x0000 */

/* ADCBUFF at 0x029E, reset 0x0000 */

/* ADCON1 at 0x02A0, reset 0x0000 */
typedef struct tagADCON1BITS {
    union {
        struct {
            uint16_t DONE:1;
            uint16_t SAMP:1;
            uint16_t ASAM:1;
            uint16_t SIMSAM:1;
            uint16_t :1;
            uint16_t SSRC:3;
            uint16_t FORM:2;
            uint16_t :3;
            uint16_t ADSIDL:1;
            uint16_t :1;
            uint16_t ADON:1;
        };
        struct {
            uint16_t :5;
            uint16_t SSRC0:1;
            uint16_t SSRC1:1;
            uint16_t SSRC2:1;
            uint16_t FORM0:1;
            uint16_t FORM1:1;
        };
    };
} VMCU_MAY_ALIAS ADCON1BITS;

/* ADCON2 at 0x02A2, reset 0x0000 */
typedef struct tagADCON2BITS {
    union {
        struct {
            uint16_t ALTS:1;
            uint16_t BUFM:1;
            uint16_t SMPI:4;
            uint16_t :1;
            uint16_t BUFS:1;
            uint16_t CHPS:2;
            uint16_t CSCNA:1;
            uint16_t :2;
            uint16_t VCFG:3;
        };
        struct {
            uint16_t :2;
            uint16_t SMPI0:1;
            uint16_t SMPI1:1;
            uint16_t SMPI2:1;
            uint16_t SMPI3:1;
            uint16_t :2;
            uint16_t CHPS0:1;
            uint16_t CHPS1:1;
            uint16_t :3;
            uint16_t VCFG0:1;
            uint16_t VCFG1:1;
            uint16_t VCFG2:1;
        };
    };
} VMCU_MAY_ALIAS ADCON2BITS;

/* ADCON3 at 0x02A4, reset 0x0000 */
typedef struct tagADCON3BITS {
    union {
        struct {
            uint16_t ADCS:6;
            uint16_t :1;
            uint16_t ADRC:1;
            uint16_t SAMC:5;
        };
        struct {
            uint16_t ADCS0:1;
            uint16_t ADCS1:1;
            uint16_t ADCS2:1;
            uint16_t ADCS3:1;
            uint16_t ADCS4:1;
            uint16_t ADCS5:1;
            uint16_t :2;
            uint16_t SAMC0:1;
            uint16_t SAMC1:1;
            uint16_t SAMC2:1;
            uint16_t SAMC3:1;
            uint16_t SAMC4:1;
        };
    };
} VMCU_MAY_ALIAS ADCON3BITS;

/* ADCHS at 0x02A6, reset 0x0000 */
typedef struct tagADCHSBITS {
    union {
        struct {
            uint16_t CH0SA:4;
            uint16_t CH0NA:1;
            uint16_t CH123SA:1;
            uint16_t CH123NA:2;
            uint16_t CH0SB:4;
            uint16_t CH0NB:1;
            uint16_t CH123SB:1;
            uint16_t CH123NB:2;
        };
        struct {
            uint16_t CH0SA0:1;
            uint16_t CH0SA1:1;
            uint16_t CH0SA2:1;
            uint16_t CH0SA3:1;
            uint16_t :2;
            uint16_t CH123NA0:1;
            uint16_t CH123NA1:1;
            uint16_t CH0SB0:1;
            uint16_t CH0SB1:1;
            uint16_t CH0SB2:1;
            uint16_t CH0SB3:1;
            uint16_t :2;
            uint16_t CH123NB0:1;
            uint16_t CH123NB1:1;
        };
    };
} VMCU_MAY_ALIAS ADCHSBITS;

/* ADPCFG at 0x02A8, reset 0x0000 */
typedef struct tagADPCFGBITS {
    uint16_t PCFG0:1;
    uint16_t PCFG1:1;
    uint16_t PCFG2:1;
    uint16_t PCFG3:1;
    uint16_t PCFG4:1;
    uint16_t PCFG5:1;
} VMCU_MAY_ALIAS ADPCFGBITS;

/* ADCSSL at 0x02AA, reset 0x0000 */
typedef struct tagADCSSLBITS {
    uint16_t CSSL0:1;
    uint16_t CSSL1:1;
    uint16_t CSSL2:1;
    uint16_t CSSL3:1;
    uint16_t CSSL4:1;
    uint16_t CSSL5:1;
} VMCU_MAY_ALIAS ADCSSLBITS;

/* TRISB at 0x02C6, reset 0x003F */
typedef struct tagTRISBBITS {
    uint16_t TRISB0:1;
    uint16_t TRISB1:1;
    uint16_t TRISB2:1;
    uint16_t TRISB3:1;
    uint16_t TRISB4:1;
    uint16_t TRISB5:1;
} VMCU_MAY_ALIAS TRISBBITS;

/* PORTB at 0x02C8, reset 0x0000 */
typedef struct tagPORTBBITS {
    uint16_t RB0:1;
    uint16_t RB1:1;
    uint16_t RB2:1;
    uint16_t RB3:1;
    uint16_t RB4:1;
    uint16_t RB5:1;
} VMCU_MAY_ALIAS PORTBBITS;

/* LATB at 0x02CA, reset 0x0000 */
typedef struct tagLATBBITS {
    uint16_t LATB0:1;
    uint16_t LATB1:1;
    uint16_t LATB2:1;
    uint16_t LATB3:1;
    uint16_t LATB4:1;
    uint16_t LATB5:1;
} VMCU_MAY_ALIAS LATBBITS;

/* TRISC at 0x02CC, reset 0xE000 */
typedef struct tagTRISCBITS {
    uint16_t :13;
    uint16_t TRISC13:1;
    uint16_t TRISC14:1;
    uint16_t TRISC15:1;
} VMCU_MAY_ALIAS TRISCBITS;

/* PORTC at 0x02CE, reset 0x0000 */
typedef struct tagPORTCBITS {
    uint16_t :13;
    uint16_t RC13:1;
    uint16_t RC14:1;
    uint16_t RC15:1;
} VMCU_MAY_ALIAS PORTCBITS;

/* LATC at 0x02D0, reset 0x0000 */
typedef struct tagLATCBITS {
    uint16_t :13;
    uint16_t LATC13:1;
    uint16_t LATC14:1;
    uint16_t LATC15:1;
} VMCU_MAY_ALIAS LATCBITS;

/* TRISD at 0x02D2, reset 0x0003 */
typedef struct tagTRISDBITS {
    uint16_t TRISD0:1;
    uint16_t TRISD1:1;
} VMCU_MAY_ALIAS TRISDBITS;

/* PORTD at 0x02D4, reset 0x0000 */
typedef struct tagPORTDBITS {
    uint16_t RD0:1;
    uint16_t RD1:1;
} VMCU_MAY_ALIAS PORTDBITS;

/* LATD at 0x02D6, reset 0x0000 */
typedef struct tagLATDBITS {
    uint16_t LATD0:1;
    uint16_t LATD1:1;
} VMCU_MAY_ALIAS LATDBITS;

/* TRISE at 0x02D8, reset 0x013F */
typedef struct tagTRISEBITS {
    uint16_t TRISE0:1;
    uint16_t TRISE1:1;
    uint16_t TRISE2:1;
    uint16_t TRISE3:1;
    uint16_t TRISE4:1;
    uint16_t TRISE5:1;
    uint16_t :2;
    uint16_t TRISE8:1;
} VMCU_MAY_ALIAS TRISEBITS;

/* PORTE at 0x02DA, reset 0x0000 */
typedef struct tagPORTEBITS {
    uint16_t RE0:1;
    uint16_t RE1:1;
    uint16_t RE2:1;
    uint16_t RE3:1;
    uint16_t RE4:1;
    uint16_t RE5:1;
    uint16_t :2;
    uint16_t RE8:1;
} VMCU_MAY_ALIAS PORTEBITS;

/* LATE at 0x02DC, reset 0x0000 */
typedef struct tagLATEBITS {
    uint16_t LATE0:1;
    uint16_t LATE1:1;
    uint16_t LATE2:1;
    uint16_t LATE3:1;
    uint16_t LATE4:1;
    uint16_t LATE5:1;
    uint16_t :2;
    uint16_t LATE8:1;
} VMCU_MAY_ALIAS LATEBITS;

/* TRISF at 0x02DE, reset 0x000C */
typedef struct tagTRISFBITS {
    uint16_t :2;
    uint16_t TRISF2:1;
    uint16_t TRISF3:1;
} VMCU_MAY_ALIAS TRISFBITS;

/* PORTF at 0x02E0, reset 0x0000 */
typedef struct tagPORTFBITS {
    uint16_t :2;
    uint16_t RF2:1;
    uint16_t RF3:1;
} VMCU_MAY_ALIAS PORTFBITS;

/* LATF at 0x02E2, reset 0x0000 */
typedef struct tagLATFBITS {
    uint16_t :2;
    uint16_t LATF2:1;
    uint16_t LATF3:1;
} VMCU_MAY_ALIAS LATFBITS;

/* RCON at 0x0740, reset 0x0003 */
typedef struct tagRCONBITS {
    uint16_t POR:1;
    uint16_t BOR:1;
    uint16_t IDLE:1;
    uint16_t SLEEP:1;
    uint16_t WDTO:1;
    uint16_t SWDTEN:1;
    uint16_t SWR:1;
    uint16_t EXTR:1;
    uint16_t :5;
    uint16_t BGST:1;
    uint16_t IOPUWR:1;
    uint16_t TRAPR:1;
} VMCU_MAY_ALIAS RCONBITS;

/* The registers: each name is a word of the SFR file (include/vmcu_sfr.h). */
#define SR (vmcu_sfr_file[0x0042u >> 1])
#define SRbits (*(volatile SRBITS *)&vmcu_sfr_file[0x0042u >> 1])
#define CORCON (vmcu_sfr_file[0x0044u >> 1])
#define CORCONbits (*(volatile CORCONBITS *)&vmcu_sfr_file[0x0044u >> 1])
#define DISICNT (vmcu_sfr_file[0x0052u >> 1])
#define INTCON1 (vmcu_sfr_file[0x0080u >> 1])
#define INTCON1bits (*(volatile INTCON1BITS *)&vmcu_sfr_file[0x0080u >> 1])
#define INTCON2 (vmcu_sfr_file[0x0082u >> 1])
#define INTCON2bits (*(volatile INTCON2BITS *)&vmcu_sfr_file[0x0082u >> 1])
#define IFS0 (vmcu_sfr_file[0x0084u >> 1])
#define IFS0bits (*(volatile IFS0BITS *)&vmcu_sfr_file[0x0084u >> 1])
#define IFS1 (vmcu_sfr_file[0x0086u >> 1])
#define IFS1bits (*(volatile IFS1BITS *)&vmcu_sfr_file[0x0086u >> 1])
#define IFS2 (vmcu_sfr_file[0x0088u >> 1])
#define IFS2bits (*(volatile IFS2BITS *)&vmcu_sfr_file[0x0088u >> 1])
#define IEC0 (vmcu_sfr_file[0x008Cu >> 1])
#define IEC0bits (*(volatile IEC0BITS *)&vmcu_sfr_file[0x008Cu >> 1])
#define IEC1 (vmcu_sfr_file[0x008Eu >> 1])
#define IEC1bits (*(volatile IEC1BITS *)&vmcu_sfr_file[0x008Eu >> 1])
#define IEC2 (vmcu_sfr_file[0x0090u >> 1])
#define IEC2bits (*(volatile IEC2BITS *)&vmcu_sfr_file[0x0090u >> 1])
#define IPC0 (vmcu_sfr_file[0x0094u >> 1])
#define IPC0bits (*(volatile IPC0BITS *)&vmcu_sfr_file[0x0094u >> 1])
#define IPC1 (vmcu_sfr_file[0x0096u >> 1])
#define IPC1bits (*(volatile IPC1BITS *)&vmcu_sfr_file[0x0096u >> 1])
#define IPC2 (vmcu_sfr_file[0x0098u >> 1])
#define IPC2bits (*(volatile IPC2BITS *)&vmcu_sfr_file[0x0098u >> 1])
#define IPC3 (vmcu_sfr_file[0x009Au >> 1])
#define IPC3bits (*(volatile IPC3BITS *)&vmcu_sfr_file[0x009Au >> 1])
#define IPC4 (vmcu_sfr_file[0x009Cu >> 1])
#define IPC4bits (*(volatile IPC4BITS *)&vmcu_sfr_file[0x009Cu >> 1])
#define IPC5 (vmcu_sfr_file[0x009Eu >> 1])
#define IPC5bits (*(volatile IPC5BITS *)&vmcu_sfr_file[0x009Eu >> 1])
#define IPC6 (vmcu_sfr_file[0x00A0u >> 1])
#define IPC6bits (*(volatile IPC6BITS *)&vmcu_sfr_file[0x00A0u >> 1])
#define IPC7 (vmcu_sfr_file[0x00A2u >> 1])
#define IPC8 (vmcu_sfr_file[0x00A4u >> 1])
#define IPC9 (vmcu_sfr_file[0x00A6u >> 1])
#define IPC9bits (*(volatile IPC9BITS *)&vmcu_sfr_file[0x00A6u >> 1])
#define IPC10 (vmcu_sfr_file[0x00A8u >> 1])
#define IPC10bits (*(volatile IPC10BITS *)&vmcu_sfr_file[0x00A8u >> 1])
#define IPC11 (vmcu_sfr_file[0x00AAu >> 1])
#define CNEN1 (vmcu_sfr_file[0x00C0u >> 1])
#define CNEN1bits (*(volatile CNEN1BITS *)&vmcu_sfr_file[0x00C0u >> 1])
#define CNPU1 (vmcu_sfr_file[0x00C4u >> 1])
#define CNPU1bits (*(volatile CNPU1BITS *)&vmcu_sfr_file[0x00C4u >> 1])
#define TMR1 (vmcu_sfr_file[0x0100u >> 1])
#define PR1 (vmcu_sfr_file[0x0102u >> 1])
#define T1CON (vmcu_sfr_file[0x0104u >> 1])
#define T1CONbits (*(volatile T1CONBITS *)&vmcu_sfr_file[0x0104u >> 1])
#define TMR2 (vmcu_sfr_file[0x0106u >> 1])
#define TMR3HLD (vmcu_sfr_file[0x0108u >> 1])
#define TMR3 (vmcu_sfr_file[0x010Au >> 1])
#define PR2 (vmcu_sfr_file[0x010Cu >> 1])
#define PR3 (vmcu_sfr_file[0x010Eu >> 1])
#define T2CON (vmcu_sfr_file[0x0110u >> 1])
#define T2CONbits (*(volatile T2CONBITS *)&vmcu_sfr_file[0x0110u >> 1])
#define T3CON (vmcu_sfr_file[0x0112u >> 1])
#define T3CONbits (*(volatile T3CONBITS *)&vmcu_sfr_file[0x0112u >> 1])
#define QEICON (vmcu_sfr_file[0x0122u >> 1])
#define QEICONbits (*(volatile QEICONBITS *)&vmcu_sfr_file[0x0122u >> 1])
#define DFLTCON (vmcu_sfr_file[0x0124u >> 1])
#define DFLTCONbits (*(volatile DFLTCONBITS *)&vmcu_sfr_file[0x0124u >> 1])
#define POSCNT (vmcu_sfr_file[0x0126u >> 1])
#define MAXCNT (vmcu_sfr_file[0x0128u >> 1])
#define IC1BUF (vmcu_sfr_file[0x0140u >> 1])
#define IC1CON (vmcu_sfr_file[0x0142u >> 1])
#define IC1CONbits (*(volatile IC1CONBITS *)&vmcu_sfr_file[0x0142u >> 1])
#define IC2BUF (vmcu_sfr_file[0x0144u >> 1])
#define IC2CON (vmcu_sfr_file[0x0146u >> 1])
#define IC2CONbits (*(volatile IC2CONBITS *)&vmcu_sfr_file[0x0146u >> 1])
#define IC7BUF (vmcu_sfr_file[0x0158u >> 1])
#define IC7CON (vmcu_sfr_file[0x015Au >> 1])
#define IC7CONbits (*(volatile IC7CONBITS *)&vmcu_sfr_file[0x015Au >> 1])
#define IC8BUF (vmcu_sfr_file[0x015Cu >> 1])
#define IC8CON (vmcu_sfr_file[0x015Eu >> 1])
#define IC8CONbits (*(volatile IC8CONBITS *)&vmcu_sfr_file[0x015Eu >> 1])
#define PTCON (vmcu_sfr_file[0x01C0u >> 1])
#define PTCONbits (*(volatile PTCONBITS *)&vmcu_sfr_file[0x01C0u >> 1])
#define PTMR (vmcu_sfr_file[0x01C2u >> 1])
#define PTMRbits (*(volatile PTMRBITS *)&vmcu_sfr_file[0x01C2u >> 1])
#define PTPER (vmcu_sfr_file[0x01C4u >> 1])
#define SEVTCMP (vmcu_sfr_file[0x01C6u >> 1])
#define SEVTCMPbits (*(volatile SEVTCMPBITS *)&vmcu_sfr_file[0x01C6u >> 1])
#define PWMCON1 (vmcu_sfr_file[0x01C8u >> 1])
#define PWMCON1bits (*(volatile PWMCON1BITS *)&vmcu_sfr_file[0x01C8u >> 1])
#define PWMCON2 (vmcu_sfr_file[0x01CAu >> 1])
#define PWMCON2bits (*(volatile PWMCON2BITS *)&vmcu_sfr_file[0x01CAu >> 1])
#define DTCON1 (vmcu_sfr_file[0x01CCu >> 1])
#define DTCON1bits (*(volatile DTCON1BITS *)&vmcu_sfr_file[0x01CCu >> 1])
#define FLTACON (vmcu_sfr_file[0x01D0u >> 1])
#define FLTACONbits (*(volatile FLTACONBITS *)&vmcu_sfr_file[0x01D0u >> 1])
#define OVDCON (vmcu_sfr_file[0x01D4u >> 1])
#define OVDCONbits (*(volatile OVDCONBITS *)&vmcu_sfr_file[0x01D4u >> 1])
#define PDC1 (vmcu_sfr_file[0x01D6u >> 1])
#define PDC2 (vmcu_sfr_file[0x01D8u >> 1])
#define PDC3 (vmcu_sfr_file[0x01DAu >> 1])
#define U1MODE (vmcu_sfr_file[0x020Cu >> 1])
#define U1MODEbits (*(volatile U1MODEBITS *)&vmcu_sfr_file[0x020Cu >> 1])
#define U1STA (vmcu_sfr_file[0x020Eu >> 1])
#define U1STAbits (*(volatile U1STABITS *)&vmcu_sfr_file[0x020Eu >> 1])
#define U1TXREG (vmcu_sfr_file[0x0210u >> 1])
/* no U1TXREGbits: write U1TXREG as a whole word */
#define U1RXREG (vmcu_sfr_file[0x0212u >> 1])
#define U1RXREGbits (*(volatile U1RXREGBITS *)&vmcu_sfr_file[0x0212u >> 1])
#define U1BRG (vmcu_sfr_file[0x0214u >> 1])
#define ADCBUF0 (vmcu_sfr_file[0x0280u >> 1])
#define ADCBUF1 (vmcu_sfr_file[0x0282u >> 1])
#define ADCBUF2 (vmcu_sfr_file[0x0284u >> 1])
#define ADCBUF3 (vmcu_sfr_file[0x0286u >> 1])
#define ADCBUF4 (vmcu_sfr_file[0x0288u >> 1])
#define ADCBUF5 (vmcu_sfr_file[0x028Au >> 1])
#define ADCBUF6 (vmcu_sfr_file[0x028Cu >> 1])
#define ADCBUF7 (vmcu_sfr_file[0x028Eu >> 1])
#define ADCBUF8 (vmcu_sfr_file[0x0290u >> 1])
#define ADCBUF9 (vmcu_sfr_file[0x0292u >> 1])
#define ADCBUFA (vmcu_sfr_file[0x0294u >> 1])
#define ADCBUFB (vmcu_sfr_file[0x0296u >> 1])
#define ADCBUFC (vmcu_sfr_file[0x0298u >> 1])
#define ADCBUFD (vmcu_sfr_file[0x029Au >> 1])
#define ADCBUFE (vmcu_sfr_file[0x029Cu >> 1])
#define ADCBUFF (vmcu_sfr_file[0x029Eu >> 1])
#define ADCON1 (vmcu_sfr_file[0x02A0u >> 1])
#define ADCON1bits (*(volatile ADCON1BITS *)&vmcu_sfr_file[0x02A0u >> 1])
#define ADCON2 (vmcu_sfr_file[0x02A2u >> 1])
#define ADCON2bits (*(volatile ADCON2BITS *)&vmcu_sfr_file[0x02A2u >> 1])
#define ADCON3 (vmcu_sfr_file[0x02A4u >> 1])
#define ADCON3bits (*(volatile ADCON3BITS *)&vmcu_sfr_file[0x02A4u >> 1])
#define ADCHS (vmcu_sfr_file[0x02A6u >> 1])
#define ADCHSbits (*(volatile ADCHSBITS *)&vmcu_sfr_file[0x02A6u >> 1])
#define ADPCFG (vmcu_sfr_file[0x02A8u >> 1])
#define ADPCFGbits (*(volatile ADPCFGBITS *)&vmcu_sfr_file[0x02A8u >> 1])
#define ADCSSL (vmcu_sfr_file[0x02AAu >> 1])
#define ADCSSLbits (*(volatile ADCSSLBITS *)&vmcu_sfr_file[0x02AAu >> 1])
#define TRISB (vmcu_sfr_file[0x02C6u >> 1])
#define TRISBbits (*(volatile TRISBBITS *)&vmcu_sfr_file[0x02C6u >> 1])
#define PORTB (vmcu_sfr_file[0x02C8u >> 1])
#define PORTBbits (*(volatile PORTBBITS *)&vmcu_sfr_file[0x02C8u >> 1])
#define LATB (vmcu_sfr_file[0x02CAu >> 1])
#define LATBbits (*(volatile LATBBITS *)&vmcu_sfr_file[0x02CAu >> 1])
#define TRISC (vmcu_sfr_file[0x02CCu >> 1])
#define TRISCbits (*(volatile TRISCBITS *)&vmcu_sfr_file[0x02CCu >> 1])
#define PORTC (vmcu_sfr_file[0x02CEu >> 1])
#define PORTCbits (*(volatile PORTCBITS *)&vmcu_sfr_file[0x02CEu >> 1])
#define LATC (vmcu_sfr_file[0x02D0u >> 1])
#define LATCbits (*(volatile LATCBITS *)&vmcu_sfr_file[0x02D0u >> 1])
#define TRISD (vmcu_sfr_file[0x02D2u >> 1])
#define TRISDbits (*(volatile TRISDBITS *)&vmcu_sfr_file[0x02D2u >> 1])
#define PORTD (vmcu_sfr_file[0x02D4u >> 1])
#define PORTDbits (*(volatile PORTDBITS *)&vmcu_sfr_file[0x02D4u >> 1])
#define LATD (vmcu_sfr_file[0x02D6u >> 1])
#define LATDbits (*(volatile LATDBITS *)&vmcu_sfr_file[0x02D6u >> 1])
#define TRISE (vmcu_sfr_file[0x02D8u >> 1])
#define TRISEbits (*(volatile TRISEBITS *)&vmcu_sfr_file[0x02D8u >> 1])
#define PORTE (vmcu_sfr_file[0x02DAu >> 1])
#define PORTEbits (*(volatile PORTEBITS *)&vmcu_sfr_file[0x02DAu >> 1])
#define LATE (vmcu_sfr_file[0x02DCu >> 1])
#define LATEbits (*(volatile LATEBITS *)&vmcu_sfr_file[0x02DCu >> 1])
#define TRISF (vmcu_sfr_file[0x02DEu >> 1])
#define TRISFbits (*(volatile TRISFBITS *)&vmcu_sfr_file[0x02DEu >> 1])
#define PORTF (vmcu_sfr_file[0x02E0u >> 1])
#define PORTFbits (*(volatile PORTFBITS *)&vmcu_sfr_file[0x02E0u >> 1])
#define LATF (vmcu_sfr_file[0x02E2u >> 1])
#define LATFbits (*(volatile LATFBITS *)&vmcu_sfr_file[0x02E2u >> 1])
#define RCON (vmcu_sfr_file[0x0740u >> 1])
#define RCONbits (*(volatile RCONBITS *)&vmcu_sfr_file[0x0740u >> 1])

/* Field shorthands (_U1RXIF = IFS0bits.U1RXIF); names used by two registers and
 * one- or two-letter names are left out. */
#define _ABAUD U1MODEbits.ABAUD
#define _ACCSAT CORCONbits.ACCSAT
#define _ADCS ADCON3bits.ADCS
#define _ADCS0 ADCON3bits.ADCS0
#define _ADCS1 ADCON3bits.ADCS1
#define _ADCS2 ADCON3bits.ADCS2
#define _ADCS3 ADCON3bits.ADCS3
#define _ADCS4 ADCON3bits.ADCS4
#define _ADCS5 ADCON3bits.ADCS5
#define _ADDEN U1STAbits.ADDEN
#define _ADDRERR INTCON1bits.ADDRERR
#define _ADIE IEC0bits.ADIE
#define _ADIF IFS0bits.ADIF
#define _ADIP IPC2bits.ADIP
#define _ADIP0 IPC2bits.ADIP0
#define _ADIP1 IPC2bits.ADIP1
#define _ADIP2 IPC2bits.ADIP2
#define _ADON ADCON1bits.ADON
#define _ADRC ADCON3bits.ADRC
#define _ADSIDL ADCON1bits.ADSIDL
#define _ALTIO U1MODEbits.ALTIO
#define _ALTIVT INTCON2bits.ALTIVT
#define _ALTS ADCON2bits.ALTS
#define _ASAM ADCON1bits.ASAM
#define _BGST RCONbits.BGST
#define _BOR RCONbits.BOR
#define _BUFM ADCON2bits.BUFM
#define _BUFS ADCON2bits.BUFS
#define _C1IE IEC1bits.C1IE
#define _C1IF IFS1bits.C1IF
#define _C1IP IPC6bits.C1IP
#define _C1IP0 IPC6bits.C1IP0
#define _C1IP1 IPC6bits.C1IP1
#define _C1IP2 IPC6bits.C1IP2
#define _CEID DFLTCONbits.CEID
#define _CH0NA ADCHSbits.CH0NA
#define _CH0NB ADCHSbits.CH0NB
#define _CH0SA ADCHSbits.CH0SA
#define _CH0SA0 ADCHSbits.CH0SA0
#define _CH0SA1 ADCHSbits.CH0SA1
#define _CH0SA2 ADCHSbits.CH0SA2
#define _CH0SA3 ADCHSbits.CH0SA3
#define _CH0SB ADCHSbits.CH0SB
#define _CH0SB0 ADCHSbits.CH0SB0
#define _CH0SB1 ADCHSbits.CH0SB1
#define _CH0SB2 ADCHSbits.CH0SB2
#define _CH0SB3 ADCHSbits.CH0SB3
#define _CH123NA ADCHSbits.CH123NA
#define _CH123NA0 ADCHSbits.CH123NA0
#define _CH123NA1 ADCHSbits.CH123NA1
#define _CH123NB ADCHSbits.CH123NB
#define _CH123NB0 ADCHSbits.CH123NB0
#define _CH123NB1 ADCHSbits.CH123NB1
#define _CH123SA ADCHSbits.CH123SA
#define _CH123SB ADCHSbits.CH123SB
#define _CHPS ADCON2bits.CHPS
#define _CHPS0 ADCON2bits.CHPS0
#define _CHPS1 ADCON2bits.CHPS1
#define _CN0IE CNEN1bits.CN0IE
#define _CN0PUE CNPU1bits.CN0PUE
#define _CN1IE CNEN1bits.CN1IE
#define _CN1PUE CNPU1bits.CN1PUE
#define _CN2IE CNEN1bits.CN2IE
#define _CN2PUE CNPU1bits.CN2PUE
#define _CN3IE CNEN1bits.CN3IE
#define _CN3PUE CNPU1bits.CN3PUE
#define _CN4IE CNEN1bits.CN4IE
#define _CN4PUE CNPU1bits.CN4PUE
#define _CN5IE CNEN1bits.CN5IE
#define _CN5PUE CNPU1bits.CN5PUE
#define _CN6IE CNEN1bits.CN6IE
#define _CN6PUE CNPU1bits.CN6PUE
#define _CN7IE CNEN1bits.CN7IE
#define _CN7PUE CNPU1bits.CN7PUE
#define _CNIE IEC0bits.CNIE
#define _CNIF IFS0bits.CNIF
#define _CNIP IPC3bits.CNIP
#define _CNIP0 IPC3bits.CNIP0
#define _CNIP1 IPC3bits.CNIP1
#define _CNIP2 IPC3bits.CNIP2
#define _CNTERR QEICONbits.CNTERR
#define _COVTE INTCON1bits.COVTE
#define _CSCNA ADCON2bits.CSCNA
#define _CSSL0 ADCSSLbits.CSSL0
#define _CSSL1 ADCSSLbits.CSSL1
#define _CSSL2 ADCSSLbits.CSSL2
#define _CSSL3 ADCSSLbits.CSSL3
#define _CSSL4 ADCSSLbits.CSSL4
#define _CSSL5 ADCSSLbits.CSSL5
#define _DISI INTCON2bits.DISI
#define _DL0 CORCONbits.DL0
#define _DL1 CORCONbits.DL1
#define _DL2 CORCONbits.DL2
#define _DONE ADCON1bits.DONE
#define _DTA DTCON1bits.DTA
#define _DTAPS DTCON1bits.DTAPS
#define _DTB DTCON1bits.DTB
#define _DTBPS DTCON1bits.DTBPS
#define _EDT CORCONbits.EDT
#define _EXTR RCONbits.EXTR
#define _FAEN1 FLTACONbits.FAEN1
#define _FAEN2 FLTACONbits.FAEN2
#define _FAEN3 FLTACONbits.FAEN3
#define _FAOV1H FLTACONbits.FAOV1H
#define _FAOV1L FLTACONbits.FAOV1L
#define _FAOV2H FLTACONbits.FAOV2H
#define _FAOV2L FLTACONbits.FAOV2L
#define _FAOV3H FLTACONbits.FAOV3H
#define _FAOV3L FLTACONbits.FAOV3L
#define _FERR U1STAbits.FERR
#define _FLTAIE IEC2bits.FLTAIE
#define _FLTAIF IFS2bits.FLTAIF
#define _FLTAIP IPC10bits.FLTAIP
#define _FLTAIP0 IPC10bits.FLTAIP0
#define _FLTAIP1 IPC10bits.FLTAIP1
#define _FLTAIP2 IPC10bits.FLTAIP2
#define _FLTAM FLTACONbits.FLTAM
#define _FORM ADCON1bits.FORM
#define _FORM0 ADCON1bits.FORM0
#define _FORM1 ADCON1bits.FORM1
#define _IC1IE IEC0bits.IC1IE
#define _IC1IF IFS0bits.IC1IF
#define _IC1IP IPC0bits.IC1IP
#define _IC1IP0 IPC0bits.IC1IP0
#define _IC1IP1 IPC0bits.IC1IP1
#define _IC1IP2 IPC0bits.IC1IP2
#define _IC2IE IEC0bits.IC2IE
#define _IC2IF IFS0bits.IC2IF
#define _IC2IP IPC1bits.IC2IP
#define _IC2IP0 IPC1bits.IC2IP0
#define _IC2IP1 IPC1bits.IC2IP1
#define _IC2IP2 IPC1bits.IC2IP2
#define _IC7IE IEC1bits.IC7IE
#define _IC7IF IFS1bits.IC7IF
#define _IC7IP IPC4bits.IC7IP
#define _IC7IP0 IPC4bits.IC7IP0
#define _IC7IP1 IPC4bits.IC7IP1
#define _IC7IP2 IPC4bits.IC7IP2
#define _IC8IE IEC1bits.IC8IE
#define _IC8IF IFS1bits.IC8IF
#define _IC8IP IPC4bits.IC8IP
#define _IC8IP0 IPC4bits.IC8IP0
#define _IC8IP1 IPC4bits.IC8IP1
#define _IC8IP2 IPC4bits.IC8IP2
#define _IDLE RCONbits.IDLE
#define _IMV DFLTCONbits.IMV
#define _IMV0 DFLTCONbits.IMV0
#define _IMV1 DFLTCONbits.IMV1
#define _INDX QEICONbits.INDX
#define _INT0EP INTCON2bits.INT0EP
#define _INT0IE IEC0bits.INT0IE
#define _INT0IF IFS0bits.INT0IF
#define _INT0IP IPC0bits.INT0IP
#define _INT0IP0 IPC0bits.INT0IP0
#define _INT0IP1 IPC0bits.INT0IP1
#define _INT0IP2 IPC0bits.INT0IP2
#define _INT1EP INTCON2bits.INT1EP
#define _INT1IE IEC1bits.INT1IE
#define _INT1IF IFS1bits.INT1IF
#define _INT1IP IPC4bits.INT1IP
#define _INT1IP0 IPC4bits.INT1IP0
#define _INT1IP1 IPC4bits.INT1IP1
#define _INT1IP2 IPC4bits.INT1IP2
#define _INT2EP INTCON2bits.INT2EP
#define _INT2IE IEC1bits.INT2IE
#define _INT2IF IFS1bits.INT2IF
#define _INT2IP IPC5bits.INT2IP
#define _INT2IP0 IPC5bits.INT2IP0
#define _INT2IP1 IPC5bits.INT2IP1
#define _INT2IP2 IPC5bits.INT2IP2
#define _IOPUWR RCONbits.IOPUWR
#define _IPL SRbits.IPL
#define _IPL0 SRbits.IPL0
#define _IPL1 SRbits.IPL1
#define _IPL2 SRbits.IPL2
#define _IPL3 CORCONbits.IPL3
#define _IUE PWMCON2bits.IUE
#define _LATB0 LATBbits.LATB0
#define _LATB1 LATBbits.LATB1
#define _LATB2 LATBbits.LATB2
#define _LATB3 LATBbits.LATB3
#define _LATB4 LATBbits.LATB4
#define _LATB5 LATBbits.LATB5
#define _LATC13 LATCbits.LATC13
#define _LATC14 LATCbits.LATC14
#define _LATC15 LATCbits.LATC15
#define _LATD0 LATDbits.LATD0
#define _LATD1 LATDbits.LATD1
#define _LATE0 LATEbits.LATE0
#define _LATE1 LATEbits.LATE1
#define _LATE2 LATEbits.LATE2
#define _LATE3 LATEbits.LATE3
#define _LATE4 LATEbits.LATE4
#define _LATE5 LATEbits.LATE5
#define _LATE8 LATEbits.LATE8
#define _LATF2 LATFbits.LATF2
#define _LATF3 LATFbits.LATF3
#define _LPBACK U1MODEbits.LPBACK
#define _MATHERR INTCON1bits.MATHERR
#define _MI2CIE IEC0bits.MI2CIE
#define _MI2CIF IFS0bits.MI2CIF
#define _MI2CIP IPC3bits.MI2CIP
#define _MI2CIP0 IPC3bits.MI2CIP0
#define _MI2CIP1 IPC3bits.MI2CIP1
#define _MI2CIP2 IPC3bits.MI2CIP2
#define _NSTDIS INTCON1bits.NSTDIS
#define _NVMIE IEC0bits.NVMIE
#define _NVMIF IFS0bits.NVMIF
#define _NVMIP IPC3bits.NVMIP
#define _NVMIP0 IPC3bits.NVMIP0
#define _NVMIP1 IPC3bits.NVMIP1
#define _NVMIP2 IPC3bits.NVMIP2
#define _OAB SRbits.OAB
#define _OC1IE IEC0bits.OC1IE
#define _OC1IF IFS0bits.OC1IF
#define _OC1IP IPC0bits.OC1IP
#define _OC1IP0 IPC0bits.OC1IP0
#define _OC1IP1 IPC0bits.OC1IP1
#define _OC1IP2 IPC0bits.OC1IP2
#define _OC2IE IEC0bits.OC2IE
#define _OC2IF IFS0bits.OC2IF
#define _OC2IP IPC1bits.OC2IP
#define _OC2IP0 IPC1bits.OC2IP0
#define _OC2IP1 IPC1bits.OC2IP1
#define _OC2IP2 IPC1bits.OC2IP2
#define _OERR U1STAbits.OERR
#define _OSCFAIL INTCON1bits.OSCFAIL
#define _OSYNC PWMCON2bits.OSYNC
#define _OVATE INTCON1bits.OVATE
#define _OVBTE INTCON1bits.OVBTE
#define _PCDOUT QEICONbits.PCDOUT
#define _PCFG0 ADPCFGbits.PCFG0
#define _PCFG1 ADPCFGbits.PCFG1
#define _PCFG2 ADPCFGbits.PCFG2
#define _PCFG3 ADPCFGbits.PCFG3
#define _PCFG4 ADPCFGbits.PCFG4
#define _PCFG5 ADPCFGbits.PCFG5
#define _PDSEL U1MODEbits.PDSEL
#define _PDSEL0 U1MODEbits.PDSEL0
#define _PDSEL1 U1MODEbits.PDSEL1
#define _PEN1H PWMCON1bits.PEN1H
#define _PEN1L PWMCON1bits.PEN1L
#define _PEN2H PWMCON1bits.PEN2H
#define _PEN2L PWMCON1bits.PEN2L
#define _PEN3H PWMCON1bits.PEN3H
#define _PEN3L PWMCON1bits.PEN3L
#define _PERR U1STAbits.PERR
#define _PMOD1 PWMCON1bits.PMOD1
#define _PMOD2 PWMCON1bits.PMOD2
#define _PMOD3 PWMCON1bits.PMOD3
#define _POR RCONbits.POR
#define _POSRES QEICONbits.POSRES
#define _POUT1H OVDCONbits.POUT1H
#define _POUT1L OVDCONbits.POUT1L
#define _POUT2H OVDCONbits.POUT2H
#define _POUT2L OVDCONbits.POUT2L
#define _POUT3H OVDCONbits.POUT3H
#define _POUT3L OVDCONbits.POUT3L
#define _POVD1H OVDCONbits.POVD1H
#define _POVD1L OVDCONbits.POVD1L
#define _POVD2H OVDCONbits.POVD2H
#define _POVD2L OVDCONbits.POVD2L
#define _POVD3H OVDCONbits.POVD3H
#define _POVD3L OVDCONbits.POVD3L
#define _PSV CORCONbits.PSV
#define _PTCKPS PTCONbits.PTCKPS
#define _PTCKPS0 PTCONbits.PTCKPS0
#define _PTCKPS1 PTCONbits.PTCKPS1
#define _PTDIR PTMRbits.PTDIR
#define _PTEN PTCONbits.PTEN
#define _PTMOD PTCONbits.PTMOD
#define _PTMOD0 PTCONbits.PTMOD0
#define _PTMOD1 PTCONbits.PTMOD1
#define _PTOPS PTCONbits.PTOPS
#define _PTOPS0 PTCONbits.PTOPS0
#define _PTOPS1 PTCONbits.PTOPS1
#define _PTOPS2 PTCONbits.PTOPS2
#define _PTOPS3 PTCONbits.PTOPS3
#define _PTSIDL PTCONbits.PTSIDL
#define _PWMIE IEC2bits.PWMIE
#define _PWMIF IFS2bits.PWMIF
#define _PWMIP IPC9bits.PWMIP
#define _PWMIP0 IPC9bits.PWMIP0
#define _PWMIP1 IPC9bits.PWMIP1
#define _PWMIP2 IPC9bits.PWMIP2
#define _QECK DFLTCONbits.QECK
#define _QECK0 DFLTCONbits.QECK0
#define _QECK1 DFLTCONbits.QECK1
#define _QECK2 DFLTCONbits.QECK2
#define _QEIIE IEC2bits.QEIIE
#define _QEIIF IFS2bits.QEIIF
#define _QEIIP IPC10bits.QEIIP
#define _QEIIP0 IPC10bits.QEIIP0
#define _QEIIP1 IPC10bits.QEIIP1
#define _QEIIP2 IPC10bits.QEIIP2
#define _QEIM QEICONbits.QEIM
#define _QEIM0 QEICONbits.QEIM0
#define _QEIM1 QEICONbits.QEIM1
#define _QEIM2 QEICONbits.QEIM2
#define _QEISIDL QEICONbits.QEISIDL
#define _QEOUT DFLTCONbits.QEOUT
#define _RB0 PORTBbits.RB0
#define _RB1 PORTBbits.RB1
#define _RB2 PORTBbits.RB2
#define _RB3 PORTBbits.RB3
#define _RB4 PORTBbits.RB4
#define _RB5 PORTBbits.RB5
#define _RC13 PORTCbits.RC13
#define _RC14 PORTCbits.RC14
#define _RC15 PORTCbits.RC15
#define _RD0 PORTDbits.RD0
#define _RD1 PORTDbits.RD1
#define _RE0 PORTEbits.RE0
#define _RE1 PORTEbits.RE1
#define _RE2 PORTEbits.RE2
#define _RE3 PORTEbits.RE3
#define _RE4 PORTEbits.RE4
#define _RE5 PORTEbits.RE5
#define _RE8 PORTEbits.RE8
#define _RF2 PORTFbits.RF2
#define _RF3 PORTFbits.RF3
#define _RIDLE U1STAbits.RIDLE
#define _RND CORCONbits.RND
#define _SAB SRbits.SAB
#define _SAMC ADCON3bits.SAMC
#define _SAMC0 ADCON3bits.SAMC0
#define _SAMC1 ADCON3bits.SAMC1
#define _SAMC2 ADCON3bits.SAMC2
#define _SAMC3 ADCON3bits.SAMC3
#define _SAMC4 ADCON3bits.SAMC4
#define _SAMP ADCON1bits.SAMP
#define _SATA CORCONbits.SATA
#define _SATB CORCONbits.SATB
#define _SATDW CORCONbits.SATDW
#define _SEVOPS PWMCON2bits.SEVOPS
#define _SEVOPS0 PWMCON2bits.SEVOPS0
#define _SEVOPS1 PWMCON2bits.SEVOPS1
#define _SEVOPS2 PWMCON2bits.SEVOPS2
#define _SEVOPS3 PWMCON2bits.SEVOPS3
#define _SEVTDIR SEVTCMPbits.SEVTDIR
#define _SI2CIE IEC0bits.SI2CIE
#define _SI2CIF IFS0bits.SI2CIF
#define _SI2CIP IPC3bits.SI2CIP
#define _SI2CIP0 IPC3bits.SI2CIP0
#define _SI2CIP1 IPC3bits.SI2CIP1
#define _SI2CIP2 IPC3bits.SI2CIP2
#define _SIMSAM ADCON1bits.SIMSAM
#define _SLEEP RCONbits.SLEEP
#define _SMPI ADCON2bits.SMPI
#define _SMPI0 ADCON2bits.SMPI0
#define _SMPI1 ADCON2bits.SMPI1
#define _SMPI2 ADCON2bits.SMPI2
#define _SMPI3 ADCON2bits.SMPI3
#define _SPI1IE IEC0bits.SPI1IE
#define _SPI1IF IFS0bits.SPI1IF
#define _SPI1IP IPC2bits.SPI1IP
#define _SPI1IP0 IPC2bits.SPI1IP0
#define _SPI1IP1 IPC2bits.SPI1IP1
#define _SPI1IP2 IPC2bits.SPI1IP2
#define _SSRC ADCON1bits.SSRC
#define _SSRC0 ADCON1bits.SSRC0
#define _SSRC1 ADCON1bits.SSRC1
#define _SSRC2 ADCON1bits.SSRC2
#define _STKERR INTCON1bits.STKERR
#define _STSEL U1MODEbits.STSEL
#define _SWDTEN RCONbits.SWDTEN
#define _SWPAB QEICONbits.SWPAB
#define _SWR RCONbits.SWR
#define _T1IE IEC0bits.T1IE
#define _T1IF IFS0bits.T1IF
#define _T1IP IPC0bits.T1IP
#define _T1IP0 IPC0bits.T1IP0
#define _T1IP1 IPC0bits.T1IP1
#define _T1IP2 IPC0bits.T1IP2
#define _T2IE IEC0bits.T2IE
#define _T2IF IFS0bits.T2IF
#define _T2IP IPC1bits.T2IP
#define _T2IP0 IPC1bits.T2IP0
#define _T2IP1 IPC1bits.T2IP1
#define _T2IP2 IPC1bits.T2IP2
#define _T32 T2CONbits.T32
#define _T3IE IEC0bits.T3IE
#define _T3IF IFS0bits.T3IF
#define _T3IP IPC1bits.T3IP
#define _T3IP0 IPC1bits.T3IP0
#define _T3IP1 IPC1bits.T3IP1
#define _T3IP2 IPC1bits.T3IP2
#define _TQCKPS QEICONbits.TQCKPS
#define _TQCKPS0 QEICONbits.TQCKPS0
#define _TQCKPS1 QEICONbits.TQCKPS1
#define _TQCS QEICONbits.TQCS
#define _TQGATE QEICONbits.TQGATE
#define _TRAPR RCONbits.TRAPR
#define _TRISB0 TRISBbits.TRISB0
#define _TRISB1 TRISBbits.TRISB1
#define _TRISB2 TRISBbits.TRISB2
#define _TRISB3 TRISBbits.TRISB3
#define _TRISB4 TRISBbits.TRISB4
#define _TRISB5 TRISBbits.TRISB5
#define _TRISC13 TRISCbits.TRISC13
#define _TRISC14 TRISCbits.TRISC14
#define _TRISC15 TRISCbits.TRISC15
#define _TRISD0 TRISDbits.TRISD0
#define _TRISD1 TRISDbits.TRISD1
#define _TRISE0 TRISEbits.TRISE0
#define _TRISE1 TRISEbits.TRISE1
#define _TRISE2 TRISEbits.TRISE2
#define _TRISE3 TRISEbits.TRISE3
#define _TRISE4 TRISEbits.TRISE4
#define _TRISE5 TRISEbits.TRISE5
#define _TRISE8 TRISEbits.TRISE8
#define _TRISF2 TRISFbits.TRISF2
#define _TRISF3 TRISFbits.TRISF3
#define _TRMT U1STAbits.TRMT
#define _TSYNC T1CONbits.TSYNC
#define _U1RXIE IEC0bits.U1RXIE
#define _U1RXIF IFS0bits.U1RXIF
#define _U1RXIP IPC2bits.U1RXIP
#define _U1RXIP0 IPC2bits.U1RXIP0
#define _U1RXIP1 IPC2bits.U1RXIP1
#define _U1RXIP2 IPC2bits.U1RXIP2
#define _U1TXIE IEC0bits.U1TXIE
#define _U1TXIF IFS0bits.U1TXIF
#define _U1TXIP IPC2bits.U1TXIP
#define _U1TXIP0 IPC2bits.U1TXIP0
#define _U1TXIP1 IPC2bits.U1TXIP1
#define _U1TXIP2 IPC2bits.U1TXIP2
#define _UARTEN U1MODEbits.UARTEN
#define _UDIS PWMCON2bits.UDIS
#define _UPDN QEICONbits.UPDN
#define _UPDN_SRC QEICONbits.UPDN_SRC
#define _URX8 U1RXREGbits.URX8
#define _URXDA U1STAbits.URXDA
#define _URXISEL U1STAbits.URXISEL
#define _URXISEL0 U1STAbits.URXISEL0
#define _URXISEL1 U1STAbits.URXISEL1
#define _URXREG0 U1RXREGbits.URXREG0
#define _URXREG1 U1RXREGbits.URXREG1
#define _URXREG2 U1RXREGbits.URXREG2
#define _URXREG3 U1RXREGbits.URXREG3
#define _URXREG4 U1RXREGbits.URXREG4
#define _URXREG5 U1RXREGbits.URXREG5
#define _URXREG6 U1RXREGbits.URXREG6
#define _URXREG7 U1RXREGbits.URXREG7
#define _URXREG8 U1RXREGbits.URXREG8
#define _USIDL U1MODEbits.USIDL
#define _UTXBF U1STAbits.UTXBF
#define _UTXBRK U1STAbits.UTXBRK
#define _UTXEN U1STAbits.UTXEN
#define _UTXISEL U1STAbits.UTXISEL
#define _VCFG ADCON2bits.VCFG
#define _VCFG0 ADCON2bits.VCFG0
#define _VCFG1 ADCON2bits.VCFG1
#define _VCFG2 ADCON2bits.VCFG2
#define _WAKE U1MODEbits.WAKE
#define _WDTO RCONbits.WDTO

/* Interrupt service routines a firmware may define: ISR(_INT0Interrupt) {...} */
void _INT0Interrupt(void);
void _IC1Interrupt(void);
void _OC1Interrupt(void);
void _T1Interrupt(void);
void _IC2Interrupt(void);
void _OC2Interrupt(void);
void _T2Interrupt(void);
void _T3Interrupt(void);
void _SPI1Interrupt(void);
void _U1RXInterrupt(void);
void _U1TXInterrupt(void);
void _ADCInterrupt(void);
void _NVMInterrupt(void);
void _SI2CInterrupt(void);
void _MI2CInterrupt(void);
void _CNInterrupt(void);
void _INT1Interrupt(void);
void _IC7Interrupt(void);
void _IC8Interrupt(void);
void _INT2Interrupt(void);
void _C1Interrupt(void);
void _PWMInterrupt(void);
void _QEIInterrupt(void);
void _FLTAInterrupt(void);
void _DefaultInterrupt(void);
/* Trap handlers (docs/vmcu.md "Traps"; the vmcu raises the math error trap). */
void _OscillatorFail(void);
void _AltOscillatorFail(void);
void _AddressError(void);
void _AltAddressError(void);
void _StackError(void);
void _AltStackError(void);
void _MathError(void);
void _AltMathError(void);

#define VMCU_DEVICE_NAME "dsPIC30F4012"

#endif /* VMCU_P30F4012_H */
