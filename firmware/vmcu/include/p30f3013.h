/* GENERATED from firmware/vmcu/devices/p30f3013.sfr by firmware/vmcu/tools/gen_device.py: do not edit. */
/*
 * The dsPIC30F3013 as the firmware sees it on the virtual dsPIC30F: XC16's SFR names
 * and bit fields. Each name is a word of the SFR file, plain memory as on the chip;
 * the vmcu sees every access to it through the firmware's points
 * (firmware/vmcu/include/vmcu_sfr.h, docs/vmcu.md).
 */
#ifndef VMCU_P30F3013_H
#define VMCU_P30F3013_H

#ifndef __dsPIC30F3013__
#error "p30f3013.h needs -D__dsPIC30F3013__"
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
    uint16_t :6;
    uint16_t INT2IF:1;
    uint16_t U2RXIF:1;
    uint16_t U2TXIF:1;
} VMCU_MAY_ALIAS IFS1BITS;

/* IFS2 at 0x0088, reset 0x0000 */
typedef struct tagIFS2BITS {
    uint16_t :10;
    uint16_t LVDIF:1;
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
    uint16_t :6;
    uint16_t INT2IE:1;
    uint16_t U2RXIE:1;
    uint16_t U2TXIE:1;
} VMCU_MAY_ALIAS IEC1BITS;

/* IEC2 at 0x0090, reset 0x0000 */
typedef struct tagIEC2BITS {
    uint16_t :10;
    uint16_t LVDIE:1;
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

/* IPC4 at 0x009C, reset 0x0004 */
typedef struct tagIPC4BITS {
    union {
        struct {
            uint16_t INT1IP:3;
        };
        struct {
            uint16_t INT1IP0:1;
            uint16_t INT1IP1:1;
            uint16_t INT1IP2:1;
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

/* IPC6 at 0x00A0, reset 0x0044 */
typedef struct tagIPC6BITS {
    union {
        struct {
            uint16_t U2RXIP:3;
            uint16_t :1;
            uint16_t U2TXIP:3;
        };
        struct {
            uint16_t U2RXIP0:1;
            uint16_t U2RXIP1:1;
            uint16_t U2RXIP2:1;
            uint16_t :1;
            uint16_t U2TXIP0:1;
            uint16_t U2TXIP1:1;
            uint16_t U2TXIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC6BITS;

/* IPC10 at 0x00A8, reset 0x0400 */
typedef struct tagIPC10BITS {
    union {
        struct {
            uint16_t :8;
            uint16_t LVDIP:3;
        };
        struct {
            uint16_t :8;
            uint16_t LVDIP0:1;
            uint16_t LVDIP1:1;
            uint16_t LVDIP2:1;
        };
    };
} VMCU_MAY_ALIAS IPC10BITS;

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

/* CNEN2 at 0x00C2, reset 0x0000 */
typedef struct tagCNEN2BITS {
    uint16_t :1;
    uint16_t CN17IE:1;
    uint16_t CN18IE:1;
} VMCU_MAY_ALIAS CNEN2BITS;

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

/* CNPU2 at 0x00C6, reset 0x0000 */
typedef struct tagCNPU2BITS {
    uint16_t :1;
    uint16_t CN17PUE:1;
    uint16_t CN18PUE:1;
} VMCU_MAY_ALIAS CNPU2BITS;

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

/* OC1RS at 0x0180, reset 0x0000 */

/* OC1R at 0x0182, reset 0x0000 */

/* OC1CON at 0x0184, reset 0x0000 */
typedef struct tagOC1CONBITS {
    union {
        struct {
            uint16_t OCM:3;
            uint16_t OCTSEL:1;
            uint16_t OCFLT:1;
            uint16_t :8;
            uint16_t OCSIDL:1;
        };
        struct {
            uint16_t OCM0:1;
            uint16_t OCM1:1;
            uint16_t OCM2:1;
        };
    };
} VMCU_MAY_ALIAS OC1CONBITS;

/* OC2RS at 0x0186, reset 0x0000 */

/* OC2R at 0x0188, reset 0x0000 */

/* OC2CON at 0x018A, reset 0x0000 */
typedef struct tagOC2CONBITS {
    union {
        struct {
            uint16_t OCM:3;
            uint16_t OCTSEL:1;
            uint16_t OCFLT:1;
            uint16_t :8;
            uint16_t OCSIDL:1;
        };
        struct {
            uint16_t OCM0:1;
            uint16_t OCM1:1;
            uint16_t OCM2:1;
        };
    };
} VMCU_MAY_ALIAS OC2CONBITS;

/* I2CRCV at 0x0200, reset 0x0000 */
typedef struct tagI2CRCVBITS {
    union {
        struct {
        };
        struct {
            uint16_t I2CRCV0:1;
            uint16_t I2CRCV1:1;
            uint16_t I2CRCV2:1;
            uint16_t I2CRCV3:1;
            uint16_t I2CRCV4:1;
            uint16_t I2CRCV5:1;
            uint16_t I2CRCV6:1;
            uint16_t I2CRCV7:1;
        };
    };
} VMCU_MAY_ALIAS I2CRCVBITS;

/* I2CTRN at 0x0202, reset 0x00FF */
typedef struct tagI2CTRNBITS {
    uint16_t I2CTRN0:1;
    uint16_t I2CTRN1:1;
    uint16_t I2CTRN2:1;
    uint16_t I2CTRN3:1;
    uint16_t I2CTRN4:1;
    uint16_t I2CTRN5:1;
    uint16_t I2CTRN6:1;
    uint16_t I2CTRN7:1;
} VMCU_MAY_ALIAS I2CTRNBITS;

/* I2CBRG at 0x0204, reset 0x0000 */

/* I2CCON at 0x0206, reset 0x1000 */
typedef struct tagI2CCONBITS {
    uint16_t SEN:1;
    uint16_t RSEN:1;
    uint16_t PEN:1;
    uint16_t RCEN:1;
    uint16_t ACKEN:1;
    uint16_t ACKDT:1;
    uint16_t STREN:1;
    uint16_t GCEN:1;
    uint16_t SMEN:1;
    uint16_t DISSLW:1;
    uint16_t A10M:1;
    uint16_t IPMIEN:1;
    uint16_t SCLREL:1;
    uint16_t I2CSIDL:1;
    uint16_t :1;
    uint16_t I2CEN:1;
} VMCU_MAY_ALIAS I2CCONBITS;

/* I2CSTAT at 0x0208, reset 0x0000 */
typedef struct tagI2CSTATBITS {
    union {
        struct {
            uint16_t TBF:1;
            uint16_t RBF:1;
            uint16_t R_NOT_W:1;
            uint16_t S:1;
            uint16_t P:1;
            uint16_t D_NOT_A:1;
            uint16_t I2COV:1;
            uint16_t IWCOL:1;
            uint16_t ADD10:1;
            uint16_t GCSTAT:1;
            uint16_t BCL:1;
            uint16_t :3;
            uint16_t TRSTAT:1;
            uint16_t ACKSTAT:1;
        };
        struct {
            uint16_t :2;
            uint16_t R_W:1;
            uint16_t :2;
            uint16_t D_A:1;
        };
    };
} VMCU_MAY_ALIAS I2CSTATBITS;

/* I2CADD at 0x020A, reset 0x0000 */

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

/* U2MODE at 0x0216, reset 0x0000 */
typedef struct tagU2MODEBITS {
    union {
        struct {
            uint16_t STSEL:1;
            uint16_t PDSEL:2;
            uint16_t :2;
            uint16_t ABAUD:1;
            uint16_t LPBACK:1;
            uint16_t WAKE:1;
            uint16_t :5;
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
} VMCU_MAY_ALIAS U2MODEBITS;

/* U2STA at 0x0218, reset 0x0110 */
typedef struct tagU2STABITS {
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
} VMCU_MAY_ALIAS U2STABITS;

/* U2TXREG at 0x021A, reset 0x0000 */
typedef struct tagU2TXREGBITS {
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
} VMCU_MAY_ALIAS U2TXREGBITS;

/* U2RXREG at 0x021C, reset 0x0000 */
typedef struct tagU2RXREGBITS {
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
} VMCU_MAY_ALIAS U2RXREGBITS;

/* U2BRG at 0x021E, reset 0x0000 */

/* ADPCFG at 0x02A8, reset 0x0000 */
typedef struct tagADPCFGBITS {
    uint16_t PCFG0:1;
    uint16_t PCFG1:1;
    uint16_t PCFG2:1;
    uint16_t PCFG3:1;
    uint16_t PCFG4:1;
    uint16_t PCFG5:1;
    uint16_t PCFG6:1;
    uint16_t PCFG7:1;
    uint16_t PCFG8:1;
    uint16_t PCFG9:1;
} VMCU_MAY_ALIAS ADPCFGBITS;

/* TRISB at 0x02C6, reset 0x03FF */
typedef struct tagTRISBBITS {
    uint16_t TRISB0:1;
    uint16_t TRISB1:1;
    uint16_t TRISB2:1;
    uint16_t TRISB3:1;
    uint16_t TRISB4:1;
    uint16_t TRISB5:1;
    uint16_t TRISB6:1;
    uint16_t TRISB7:1;
    uint16_t TRISB8:1;
    uint16_t TRISB9:1;
} VMCU_MAY_ALIAS TRISBBITS;

/* PORTB at 0x02C8, reset 0x0000 */
typedef struct tagPORTBBITS {
    uint16_t RB0:1;
    uint16_t RB1:1;
    uint16_t RB2:1;
    uint16_t RB3:1;
    uint16_t RB4:1;
    uint16_t RB5:1;
    uint16_t RB6:1;
    uint16_t RB7:1;
    uint16_t RB8:1;
    uint16_t RB9:1;
} VMCU_MAY_ALIAS PORTBBITS;

/* LATB at 0x02CA, reset 0x0000 */
typedef struct tagLATBBITS {
    uint16_t LATB0:1;
    uint16_t LATB1:1;
    uint16_t LATB2:1;
    uint16_t LATB3:1;
    uint16_t LATB4:1;
    uint16_t LATB5:1;
    uint16_t LATB6:1;
    uint16_t LATB7:1;
    uint16_t LATB8:1;
    uint16_t LATB9:1;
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

/* TRISD at 0x02D2, reset 0x0300 */
typedef struct tagTRISDBITS {
    uint16_t :8;
    uint16_t TRISD8:1;
    uint16_t TRISD9:1;
} VMCU_MAY_ALIAS TRISDBITS;

/* PORTD at 0x02D4, reset 0x0000 */
typedef struct tagPORTDBITS {
    uint16_t :8;
    uint16_t RD8:1;
    uint16_t RD9:1;
} VMCU_MAY_ALIAS PORTDBITS;

/* LATD at 0x02D6, reset 0x0000 */
typedef struct tagLATDBITS {
    uint16_t :8;
    uint16_t LATD8:1;
    uint16_t LATD9:1;
} VMCU_MAY_ALIAS LATDBITS;

/* TRISF at 0x02DE, reset 0x007C */
typedef struct tagTRISFBITS {
    uint16_t :2;
    uint16_t TRISF2:1;
    uint16_t TRISF3:1;
    uint16_t TRISF4:1;
    uint16_t TRISF5:1;
    uint16_t TRISF6:1;
} VMCU_MAY_ALIAS TRISFBITS;

/* PORTF at 0x02E0, reset 0x0000 */
typedef struct tagPORTFBITS {
    uint16_t :2;
    uint16_t RF2:1;
    uint16_t RF3:1;
    uint16_t RF4:1;
    uint16_t RF5:1;
    uint16_t RF6:1;
} VMCU_MAY_ALIAS PORTFBITS;

/* LATF at 0x02E2, reset 0x0000 */
typedef struct tagLATFBITS {
    uint16_t :2;
    uint16_t LATF2:1;
    uint16_t LATF3:1;
    uint16_t LATF4:1;
    uint16_t LATF5:1;
    uint16_t LATF6:1;
} VMCU_MAY_ALIAS LATFBITS;

/* RCON at 0x0740, reset 0x0003 */
typedef struct tagRCONBITS {
    union {
        struct {
            uint16_t POR:1;
            uint16_t BOR:1;
            uint16_t IDLE:1;
            uint16_t SLEEP:1;
            uint16_t WDTO:1;
            uint16_t SWDTEN:1;
            uint16_t SWR:1;
            uint16_t EXTR:1;
            uint16_t LVDL:4;
            uint16_t LVDEN:1;
            uint16_t BGST:1;
            uint16_t IOPUWR:1;
            uint16_t TRAPR:1;
        };
        struct {
            uint16_t :8;
            uint16_t LVDL0:1;
            uint16_t LVDL1:1;
            uint16_t LVDL2:1;
            uint16_t LVDL3:1;
        };
    };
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
#define IPC10 (vmcu_sfr_file[0x00A8u >> 1])
#define IPC10bits (*(volatile IPC10BITS *)&vmcu_sfr_file[0x00A8u >> 1])
#define CNEN1 (vmcu_sfr_file[0x00C0u >> 1])
#define CNEN1bits (*(volatile CNEN1BITS *)&vmcu_sfr_file[0x00C0u >> 1])
#define CNEN2 (vmcu_sfr_file[0x00C2u >> 1])
#define CNEN2bits (*(volatile CNEN2BITS *)&vmcu_sfr_file[0x00C2u >> 1])
#define CNPU1 (vmcu_sfr_file[0x00C4u >> 1])
#define CNPU1bits (*(volatile CNPU1BITS *)&vmcu_sfr_file[0x00C4u >> 1])
#define CNPU2 (vmcu_sfr_file[0x00C6u >> 1])
#define CNPU2bits (*(volatile CNPU2BITS *)&vmcu_sfr_file[0x00C6u >> 1])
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
#define OC1RS (vmcu_sfr_file[0x0180u >> 1])
#define OC1R (vmcu_sfr_file[0x0182u >> 1])
#define OC1CON (vmcu_sfr_file[0x0184u >> 1])
#define OC1CONbits (*(volatile OC1CONBITS *)&vmcu_sfr_file[0x0184u >> 1])
#define OC2RS (vmcu_sfr_file[0x0186u >> 1])
#define OC2R (vmcu_sfr_file[0x0188u >> 1])
#define OC2CON (vmcu_sfr_file[0x018Au >> 1])
#define OC2CONbits (*(volatile OC2CONBITS *)&vmcu_sfr_file[0x018Au >> 1])
#define I2CRCV (vmcu_sfr_file[0x0200u >> 1])
#define I2CRCVbits (*(volatile I2CRCVBITS *)&vmcu_sfr_file[0x0200u >> 1])
#define I2CTRN (vmcu_sfr_file[0x0202u >> 1])
/* no I2CTRNbits: write I2CTRN as a whole word */
#define I2CBRG (vmcu_sfr_file[0x0204u >> 1])
#define I2CCON (vmcu_sfr_file[0x0206u >> 1])
#define I2CCONbits (*(volatile I2CCONBITS *)&vmcu_sfr_file[0x0206u >> 1])
#define I2CSTAT (vmcu_sfr_file[0x0208u >> 1])
#define I2CSTATbits (*(volatile I2CSTATBITS *)&vmcu_sfr_file[0x0208u >> 1])
#define I2CADD (vmcu_sfr_file[0x020Au >> 1])
#define U1MODE (vmcu_sfr_file[0x020Cu >> 1])
#define U1MODEbits (*(volatile U1MODEBITS *)&vmcu_sfr_file[0x020Cu >> 1])
#define U1STA (vmcu_sfr_file[0x020Eu >> 1])
#define U1STAbits (*(volatile U1STABITS *)&vmcu_sfr_file[0x020Eu >> 1])
#define U1TXREG (vmcu_sfr_file[0x0210u >> 1])
/* no U1TXREGbits: write U1TXREG as a whole word */
#define U1RXREG (vmcu_sfr_file[0x0212u >> 1])
#define U1RXREGbits (*(volatile U1RXREGBITS *)&vmcu_sfr_file[0x0212u >> 1])
#define U1BRG (vmcu_sfr_file[0x0214u >> 1])
#define U2MODE (vmcu_sfr_file[0x0216u >> 1])
#define U2MODEbits (*(volatile U2MODEBITS *)&vmcu_sfr_file[0x0216u >> 1])
#define U2STA (vmcu_sfr_file[0x0218u >> 1])
#define U2STAbits (*(volatile U2STABITS *)&vmcu_sfr_file[0x0218u >> 1])
#define U2TXREG (vmcu_sfr_file[0x021Au >> 1])
/* no U2TXREGbits: write U2TXREG as a whole word */
#define U2RXREG (vmcu_sfr_file[0x021Cu >> 1])
#define U2RXREGbits (*(volatile U2RXREGBITS *)&vmcu_sfr_file[0x021Cu >> 1])
#define U2BRG (vmcu_sfr_file[0x021Eu >> 1])
#define ADPCFG (vmcu_sfr_file[0x02A8u >> 1])
#define ADPCFGbits (*(volatile ADPCFGBITS *)&vmcu_sfr_file[0x02A8u >> 1])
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
#define _A10M I2CCONbits.A10M
#define _ACCSAT CORCONbits.ACCSAT
#define _ACKDT I2CCONbits.ACKDT
#define _ACKEN I2CCONbits.ACKEN
#define _ACKSTAT I2CSTATbits.ACKSTAT
#define _ADD10 I2CSTATbits.ADD10
#define _ADDRERR INTCON1bits.ADDRERR
#define _ADIE IEC0bits.ADIE
#define _ADIF IFS0bits.ADIF
#define _ADIP IPC2bits.ADIP
#define _ADIP0 IPC2bits.ADIP0
#define _ADIP1 IPC2bits.ADIP1
#define _ADIP2 IPC2bits.ADIP2
#define _ALTIO U1MODEbits.ALTIO
#define _ALTIVT INTCON2bits.ALTIVT
#define _BCL I2CSTATbits.BCL
#define _BGST RCONbits.BGST
#define _BOR RCONbits.BOR
#define _CN0IE CNEN1bits.CN0IE
#define _CN0PUE CNPU1bits.CN0PUE
#define _CN17IE CNEN2bits.CN17IE
#define _CN17PUE CNPU2bits.CN17PUE
#define _CN18IE CNEN2bits.CN18IE
#define _CN18PUE CNPU2bits.CN18PUE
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
#define _COVTE INTCON1bits.COVTE
#define _DISI INTCON2bits.DISI
#define _DISSLW I2CCONbits.DISSLW
#define _DL0 CORCONbits.DL0
#define _DL1 CORCONbits.DL1
#define _DL2 CORCONbits.DL2
#define _D_A I2CSTATbits.D_A
#define _D_NOT_A I2CSTATbits.D_NOT_A
#define _EDT CORCONbits.EDT
#define _EXTR RCONbits.EXTR
#define _GCEN I2CCONbits.GCEN
#define _GCSTAT I2CSTATbits.GCSTAT
#define _I2CEN I2CCONbits.I2CEN
#define _I2COV I2CSTATbits.I2COV
#define _I2CRCV0 I2CRCVbits.I2CRCV0
#define _I2CRCV1 I2CRCVbits.I2CRCV1
#define _I2CRCV2 I2CRCVbits.I2CRCV2
#define _I2CRCV3 I2CRCVbits.I2CRCV3
#define _I2CRCV4 I2CRCVbits.I2CRCV4
#define _I2CRCV5 I2CRCVbits.I2CRCV5
#define _I2CRCV6 I2CRCVbits.I2CRCV6
#define _I2CRCV7 I2CRCVbits.I2CRCV7
#define _I2CSIDL I2CCONbits.I2CSIDL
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
#define _IDLE RCONbits.IDLE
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
#define _IPMIEN I2CCONbits.IPMIEN
#define _IWCOL I2CSTATbits.IWCOL
#define _LATB0 LATBbits.LATB0
#define _LATB1 LATBbits.LATB1
#define _LATB2 LATBbits.LATB2
#define _LATB3 LATBbits.LATB3
#define _LATB4 LATBbits.LATB4
#define _LATB5 LATBbits.LATB5
#define _LATB6 LATBbits.LATB6
#define _LATB7 LATBbits.LATB7
#define _LATB8 LATBbits.LATB8
#define _LATB9 LATBbits.LATB9
#define _LATC13 LATCbits.LATC13
#define _LATC14 LATCbits.LATC14
#define _LATC15 LATCbits.LATC15
#define _LATD8 LATDbits.LATD8
#define _LATD9 LATDbits.LATD9
#define _LATF2 LATFbits.LATF2
#define _LATF3 LATFbits.LATF3
#define _LATF4 LATFbits.LATF4
#define _LATF5 LATFbits.LATF5
#define _LATF6 LATFbits.LATF6
#define _LVDEN RCONbits.LVDEN
#define _LVDIE IEC2bits.LVDIE
#define _LVDIF IFS2bits.LVDIF
#define _LVDIP IPC10bits.LVDIP
#define _LVDIP0 IPC10bits.LVDIP0
#define _LVDIP1 IPC10bits.LVDIP1
#define _LVDIP2 IPC10bits.LVDIP2
#define _LVDL RCONbits.LVDL
#define _LVDL0 RCONbits.LVDL0
#define _LVDL1 RCONbits.LVDL1
#define _LVDL2 RCONbits.LVDL2
#define _LVDL3 RCONbits.LVDL3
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
#define _OSCFAIL INTCON1bits.OSCFAIL
#define _OVATE INTCON1bits.OVATE
#define _OVBTE INTCON1bits.OVBTE
#define _PCFG0 ADPCFGbits.PCFG0
#define _PCFG1 ADPCFGbits.PCFG1
#define _PCFG2 ADPCFGbits.PCFG2
#define _PCFG3 ADPCFGbits.PCFG3
#define _PCFG4 ADPCFGbits.PCFG4
#define _PCFG5 ADPCFGbits.PCFG5
#define _PCFG6 ADPCFGbits.PCFG6
#define _PCFG7 ADPCFGbits.PCFG7
#define _PCFG8 ADPCFGbits.PCFG8
#define _PCFG9 ADPCFGbits.PCFG9
#define _PEN I2CCONbits.PEN
#define _POR RCONbits.POR
#define _PSV CORCONbits.PSV
#define _RB0 PORTBbits.RB0
#define _RB1 PORTBbits.RB1
#define _RB2 PORTBbits.RB2
#define _RB3 PORTBbits.RB3
#define _RB4 PORTBbits.RB4
#define _RB5 PORTBbits.RB5
#define _RB6 PORTBbits.RB6
#define _RB7 PORTBbits.RB7
#define _RB8 PORTBbits.RB8
#define _RB9 PORTBbits.RB9
#define _RBF I2CSTATbits.RBF
#define _RC13 PORTCbits.RC13
#define _RC14 PORTCbits.RC14
#define _RC15 PORTCbits.RC15
#define _RCEN I2CCONbits.RCEN
#define _RD8 PORTDbits.RD8
#define _RD9 PORTDbits.RD9
#define _RF2 PORTFbits.RF2
#define _RF3 PORTFbits.RF3
#define _RF4 PORTFbits.RF4
#define _RF5 PORTFbits.RF5
#define _RF6 PORTFbits.RF6
#define _RND CORCONbits.RND
#define _RSEN I2CCONbits.RSEN
#define _R_NOT_W I2CSTATbits.R_NOT_W
#define _R_W I2CSTATbits.R_W
#define _SAB SRbits.SAB
#define _SATA CORCONbits.SATA
#define _SATB CORCONbits.SATB
#define _SATDW CORCONbits.SATDW
#define _SCLREL I2CCONbits.SCLREL
#define _SEN I2CCONbits.SEN
#define _SI2CIE IEC0bits.SI2CIE
#define _SI2CIF IFS0bits.SI2CIF
#define _SI2CIP IPC3bits.SI2CIP
#define _SI2CIP0 IPC3bits.SI2CIP0
#define _SI2CIP1 IPC3bits.SI2CIP1
#define _SI2CIP2 IPC3bits.SI2CIP2
#define _SLEEP RCONbits.SLEEP
#define _SMEN I2CCONbits.SMEN
#define _SPI1IE IEC0bits.SPI1IE
#define _SPI1IF IFS0bits.SPI1IF
#define _SPI1IP IPC2bits.SPI1IP
#define _SPI1IP0 IPC2bits.SPI1IP0
#define _SPI1IP1 IPC2bits.SPI1IP1
#define _SPI1IP2 IPC2bits.SPI1IP2
#define _STKERR INTCON1bits.STKERR
#define _STREN I2CCONbits.STREN
#define _SWDTEN RCONbits.SWDTEN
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
#define _TBF I2CSTATbits.TBF
#define _TRAPR RCONbits.TRAPR
#define _TRISB0 TRISBbits.TRISB0
#define _TRISB1 TRISBbits.TRISB1
#define _TRISB2 TRISBbits.TRISB2
#define _TRISB3 TRISBbits.TRISB3
#define _TRISB4 TRISBbits.TRISB4
#define _TRISB5 TRISBbits.TRISB5
#define _TRISB6 TRISBbits.TRISB6
#define _TRISB7 TRISBbits.TRISB7
#define _TRISB8 TRISBbits.TRISB8
#define _TRISB9 TRISBbits.TRISB9
#define _TRISC13 TRISCbits.TRISC13
#define _TRISC14 TRISCbits.TRISC14
#define _TRISC15 TRISCbits.TRISC15
#define _TRISD8 TRISDbits.TRISD8
#define _TRISD9 TRISDbits.TRISD9
#define _TRISF2 TRISFbits.TRISF2
#define _TRISF3 TRISFbits.TRISF3
#define _TRISF4 TRISFbits.TRISF4
#define _TRISF5 TRISFbits.TRISF5
#define _TRISF6 TRISFbits.TRISF6
#define _TRSTAT I2CSTATbits.TRSTAT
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
#define _U2RXIE IEC1bits.U2RXIE
#define _U2RXIF IFS1bits.U2RXIF
#define _U2RXIP IPC6bits.U2RXIP
#define _U2RXIP0 IPC6bits.U2RXIP0
#define _U2RXIP1 IPC6bits.U2RXIP1
#define _U2RXIP2 IPC6bits.U2RXIP2
#define _U2TXIE IEC1bits.U2TXIE
#define _U2TXIF IFS1bits.U2TXIF
#define _U2TXIP IPC6bits.U2TXIP
#define _U2TXIP0 IPC6bits.U2TXIP0
#define _U2TXIP1 IPC6bits.U2TXIP1
#define _U2TXIP2 IPC6bits.U2TXIP2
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
void _INT2Interrupt(void);
void _U2RXInterrupt(void);
void _U2TXInterrupt(void);
void _LVDInterrupt(void);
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

#define VMCU_DEVICE_NAME "dsPIC30F3013"

#endif /* VMCU_P30F3013_H */
