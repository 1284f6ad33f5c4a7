/* The tests' interrupt service routines: each records that it ran and calls the body a test
 * installed, or just clears its flag. Vectors not listed here have no ISR (a trap). */
#include "target.h"
#include "vtest.h"

void (*isr_body[V_COUNT])(void);
int isr_order[64];
unsigned isr_count;

static void ran(int v)
{
    if (isr_count < 64)
        isr_order[isr_count] = v;
    isr_count++;
}

#define TEST_ISR(vec, id, flag)      \
    ISR(vec)                         \
    {                                \
        ran(id);                     \
        if (isr_body[id] != NULL)    \
            isr_body[id]();          \
        else                         \
            flag = 0;                \
    }

TEST_ISR(_INT0Interrupt, V_INT0, IFS0bits.INT0IF)
TEST_ISR(_INT1Interrupt, V_INT1, IFS1bits.INT1IF)
TEST_ISR(_INT2Interrupt, V_INT2, IFS1bits.INT2IF)
TEST_ISR(_T1Interrupt, V_T1, IFS0bits.T1IF)
TEST_ISR(_T2Interrupt, V_T2, IFS0bits.T2IF)
TEST_ISR(_T3Interrupt, V_T3, IFS0bits.T3IF)
TEST_ISR(_IC2Interrupt, V_IC2, IFS0bits.IC2IF)
TEST_ISR(_U1RXInterrupt, V_U1RX, IFS0bits.U1RXIF)
TEST_ISR(_U1TXInterrupt, V_U1TX, IFS0bits.U1TXIF)
TEST_ISR(_ADCInterrupt, V_ADC, IFS0bits.ADIF)
TEST_ISR(_CNInterrupt, V_CN, IFS0bits.CNIF)
TEST_ISR(_QEIInterrupt, V_QEI, IFS2bits.QEIIF)
TEST_ISR(_PWMInterrupt, V_PWM, IFS2bits.PWMIF)
/* The math error trap's handler: acknowledges the trap (INTCON1.MATHERR). */
TEST_ISR(_MathError, V_MATH, INTCON1bits.MATHERR)
