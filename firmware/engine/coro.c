#define _GNU_SOURCE
#include "coro.h"

#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <ucontext.h>

#if defined(__SANITIZE_ADDRESS__)
#define CORO_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define CORO_ASAN 1
#endif
#endif

#ifdef CORO_ASAN
void __sanitizer_start_switch_fiber(void **fake_stack_save, const void *bottom, size_t size);
void __sanitizer_finish_switch_fiber(void *fake_stack_save, const void **bottom_old,
                                     size_t *size_old);
#define START_SWITCH(save, bottom, size) __sanitizer_start_switch_fiber(save, bottom, size)
#define FINISH_SWITCH(save, bottom_old, size_old) \
    __sanitizer_finish_switch_fiber(save, bottom_old, size_old)
#else
#define START_SWITCH(save, bottom, size) ((void)(save), (void)(bottom), (void)(size))
#define FINISH_SWITCH(save, bottom_old, size_old) \
    ((void)(save), (void)(bottom_old), (void)(size_old))
#endif

/* The creator's context while a coroutine makes its first entry (makecontext passes ints). */
static struct {
    coro_t *c;
    coro_main_t *m;
    jmp_buf *back;
} boot;

static void trampoline(void)
{
    coro_t *c = boot.c;
    coro_main_t *m = boot.m;
    FINISH_SWITCH(NULL, &m->stack_bottom, &m->stack_size);
    /* Save this first frame and return to the creator: the real run starts at the resume. */
    if (_setjmp(c->env) == 0) {
        START_SWITCH(&c->fake_stack, m->stack_bottom, m->stack_size);
        _longjmp(*boot.back, 1);
    }
    FINISH_SWITCH(c->fake_stack, &m->stack_bottom, &m->stack_size);
    c->fn(c->arg);
    c->finished = 1;
    coro_exit(m, c);
}

int coro_init(coro_t *c, size_t stack_size, void (*fn)(void *arg), void *arg)
{
    void *st = mmap(NULL, stack_size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                    -1, 0);
    if (st == MAP_FAILED)
        return -1;
    c->stack = st;
    c->stack_size = stack_size;
    c->fn = fn;
    c->arg = arg;
    c->fake_stack = NULL;
    c->started = 0;
    c->finished = 0;
    return 0;
}

void coro_resume(coro_main_t *m, coro_t *c)
{
    if (!c->started) {
        /* First entry: build the context, enter it once to save its frame, come back (by
         * _longjmp: setcontext, not swapcontext, so nothing is saved here twice). */
        ucontext_t uc;
        jmp_buf back;
        getcontext(&uc);
        uc.uc_stack.ss_sp = c->stack;
        uc.uc_stack.ss_size = c->stack_size;
        uc.uc_link = NULL;
        makecontext(&uc, trampoline, 0);
        boot.c = c;
        boot.m = m;
        boot.back = &back;
        c->started = 1;
        if (_setjmp(back) == 0) {
            START_SWITCH(&m->fake_stack, c->stack, c->stack_size);
            setcontext(&uc);
        }
        FINISH_SWITCH(m->fake_stack, NULL, NULL);
    }
    if (_setjmp(m->env) == 0) {
        START_SWITCH(&m->fake_stack, c->stack, c->stack_size);
        _longjmp(c->env, 1);
    }
    FINISH_SWITCH(m->fake_stack, NULL, NULL);
}

void coro_yield(coro_main_t *m, coro_t *c)
{
    if (_setjmp(c->env) == 0) {
        START_SWITCH(&c->fake_stack, m->stack_bottom, m->stack_size);
        _longjmp(m->env, 1);
    }
    FINISH_SWITCH(c->fake_stack, &m->stack_bottom, &m->stack_size);
}

void coro_exit(coro_main_t *m, coro_t *c)
{
    c->finished = 1;
    START_SWITCH(NULL, m->stack_bottom, m->stack_size); /* NULL: this fiber ends */
    _longjmp(m->env, 1);
}

void coro_free(coro_t *c)
{
    if (c->stack != NULL)
        munmap(c->stack, c->stack_size);
    c->stack = NULL;
}
