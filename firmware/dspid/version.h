/* The firmware version the 'R' command returns. */
#ifndef VERSION_H
#define VERSION_H

/* A build may set another (the bring-up station's "wrong firmware" board, dspid/rules.mk). */
#ifndef DSPID_VERSION
#define DSPID_VERSION "dsPID 1.0.0 dsPIC30F4012"
#endif

#endif /* VERSION_H */
