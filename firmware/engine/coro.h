/*
 * Coroutines for the bench engine: each node's firmware runs on a stack of its own and gives
 * control back at its horizon. The first entry uses makecontext() and setcontext(); every
 * switch after that is a _setjmp/_longjmp pair (about 30 ns here, where swapcontext's signal-mask system call costs
 * over a microsecond). Under AddressSanitizer the switches are announced to it
 * (__sanitizer_start_switch_fiber / __sanitizer_finish_switch_fiber).
 */
#ifndef ENGINE_CORO_H
#define ENGINE_CORO_H

#include <setjmp.h>
#include <stddef.h>

typedef struct coro {
    jmp_buf env;
    void *stack;
    size_t stack_size;
    void (*fn)(void *arg);
    void *arg;
    void *fake_stack; /* ASan's per-fiber fake stack while switched away */
    int started;
    int finished;
} coro_t;

/* The context of the engine itself (the main stack). */
typedef struct coro_main {
    jmp_buf env;
    void *fake_stack;
    const void *stack_bottom;
    size_t stack_size;
} coro_main_t;

/* Allocate a stack for fn(arg); nothing runs until the first coro_resume(). 0 on success. */
int coro_init(coro_t *c, size_t stack_size, void (*fn)(void *arg), void *arg);
/* Run c from where it last yielded (or from fn's start) until it yields. */
void coro_resume(coro_main_t *m, coro_t *c);
/* From inside c: go back to whoever resumed it. Returns at the next resume. */
void coro_yield(coro_main_t *m, coro_t *c);
/* From inside c: go back for good (c is never resumed again). */
__attribute__((noreturn)) void coro_exit(coro_main_t *m, coro_t *c);
/* Free the stack of a coroutine that is not running. */
void coro_free(coro_t *c);

#endif /* ENGINE_CORO_H */
