# firmware/check16: the 16-bit int portability check (docs/xc16.md). Included by
# firmware/Makefile after the parts whose sources it checks.
#
#   make -C firmware check16   compile every source that goes onto the chips with a compiler
#                              whose int is 16 bits, as XC16's is, against the vmcu's device
#                              headers: dsPID's XC16_SRCS (-D__dsPIC30F4012__) and dsODO's
#                              XC16_DSODO_SRCS (-D__dsPIC30F3013__), both without
#                              config_bits.c, and the protocol library (PROTO_SRCS); objects
#                              only, no link, into build/check16/. -Werror: any warning fails.
#   make -C firmware budget    from those objects, each firmware's static RAM, worst-case
#                              stack and flash against its chip (check16/budget.py,
#                              docs/xc16.md "Resource budgets"); fails when one does not fit,
#                              writes build/check16/budget.json.
#
# The host build's 32-bit int hides what integer promotion does on the dsPIC30F: there a
# uint16_t does not promote to int but stays unsigned int, int16_t * int16_t is a 16-bit
# multiply, `1 << 16` is out of range. Here the compiler sees the chip's types and says so:
#   -Wsign-compare, -Wtype-limits (in -Wextra)   a comparison that promotion made unsigned
#   -Woverflow, -Wshift-count-overflow (default) a constant expression or shift beyond 16 bits
#   -Wsign-conversion                            a signed operand turned unsigned by a uint16_t
#                                                beside it (int16_t * uint16_t), or an
#                                                unsigned result stored into a signed type
#   -Wfloat-conversion                           an implicit float -> integer conversion, whose
#                                                valid range is 16 bits for int on the chip
# Not -Wconversion: on these sources it adds only narrowing stores the two builds share
# (uint8_t flags into 1-bit SFR fields), none a promotion difference, and silencing them would
# take casts that say nothing. Overflow of a multiply of two variables at run time is beyond
# any compiler warning; the code states its ranges (comments) and widens before it multiplies.
#
# The compiler: avr-gcc (Debian gcc-avr + avr-libc; scripts/system-deps.sh installs them). Any
# AVR has the type sizes of XC16 on the dsPIC30F: char 8, short and int 16, long 32, long long
# 64 bits, 16-bit data pointers and size_t, 32-bit double. -mmcu=atmega2560: a mainstream part
# that avr-libc fully supports; nothing is linked, so its memory sizes do not matter and any
# other AVR would do. check16/int16_canary.c fails the build unless int really is 16 bits, so
# the check cannot pass with the wrong compiler (a 32-bit-int gcc stops at its _Static_assert).
CHECK16_CC ?= avr-gcc
CHECK16_MCU ?= atmega2560
CHECK16_BUILD := $(ROOT)/build/check16
# For the budget tool (budget.py): -fstack-usage writes each object's .su file beside it (every
# function's frame), -gdwarf-4 the types that tell which functions a call through a pointer
# can reach. Neither changes the code.
CHECK16_CFLAGS := -mmcu=$(CHECK16_MCU) -std=gnu99 -Os $(WARN) -Wsign-conversion \
                  -Wfloat-conversion -Dmain=vmcu_firmware_main -fstack-usage -gdwarf-4 -MMD -MP

CHECK16_DSPID_SRCS := $(filter-out dspid/config_bits.c,$(filter dspid/%,$(XC16_SRCS)))
CHECK16_DSODO_SRCS := $(filter-out dsodo/config_bits.c,$(filter dsodo/%,$(XC16_DSODO_SRCS)))
CHECK16_PROTO_SRCS := $(patsubst $(BUILD)/obj/%.o,%.c,$(PROTO_OBJS))
CHECK16_SRCS := check16/int16_canary.c $(CHECK16_DSPID_SRCS) $(CHECK16_DSODO_SRCS) \
                $(CHECK16_PROTO_SRCS)
CHECK16_OBJS := $(CHECK16_SRCS:%.c=$(CHECK16_BUILD)/%.o)

CHECK16_CPPFLAGS_check16 :=
CHECK16_CPPFLAGS_dspid := -Idspid -Icommon -Ivmcu/include -D__dsPIC30F4012__
CHECK16_CPPFLAGS_dsodo := -Idsodo -Icommon -Ivmcu/include -D__dsPIC30F3013__
CHECK16_CPPFLAGS_common := -Icommon

.PHONY: check16 check16-cc budget
check16: $(CHECK16_OBJS)
	@echo "check16: $(words $(CHECK16_SRCS)) sources compile with a 16-bit int ($(CHECK16_CC) -mmcu=$(CHECK16_MCU))"

check16-cc:
	@command -v $(CHECK16_CC) >/dev/null 2>&1 || { \
	  echo "check16: '$(CHECK16_CC)' not found (apt-get install gcc-avr avr-libc, or scripts/system-deps.sh as root)" >&2; \
	  exit 1; }
	@test -n "$(strip $(CHECK16_DSPID_SRCS))" -a -n "$(strip $(CHECK16_DSODO_SRCS))" \
	  -a -n "$(strip $(CHECK16_PROTO_SRCS))" || { \
	  echo "check16: a source list is empty (dspid/, dsodo/ or common/rules.mk missing)" >&2; exit 1; }

$(CHECK16_BUILD)/%.o: %.c check16/rules.mk | check16-cc
	@mkdir -p $(dir $@)
	$(CHECK16_CC) $(CHECK16_CFLAGS) $(CHECK16_CPPFLAGS_$(firstword $(subst /, ,$<))) -c $< -o $@

# The resource budgets (docs/xc16.md "Resource budgets"): per --firmware its name, its chip
# and its objects (the tool reads the .su and .d files beside them).
CHECK16_BUDGET := check16/budget.py
CHECK16_DSPID_OBJS := $(CHECK16_DSPID_SRCS:%.c=$(CHECK16_BUILD)/%.o) \
                      $(CHECK16_PROTO_SRCS:%.c=$(CHECK16_BUILD)/%.o)
CHECK16_DSODO_OBJS := $(CHECK16_DSODO_SRCS:%.c=$(CHECK16_BUILD)/%.o) \
                      $(CHECK16_PROTO_SRCS:%.c=$(CHECK16_BUILD)/%.o)
budget: $(CHECK16_DSPID_OBJS) $(CHECK16_DSODO_OBJS) $(wildcard check16/budget*.py)
	python3 $(CHECK16_BUDGET) --build $(CHECK16_BUILD) --json $(CHECK16_BUILD)/budget.json \
	  --cc $(CHECK16_CC) --mcu $(CHECK16_MCU) \
	  --link-stack dsPID $(XC16_STACK_DSPID) --link-stack dsODO $(XC16_STACK_DSODO) \
	  --firmware dsPID dsPIC30F4012 $(CHECK16_DSPID_OBJS) \
	  --firmware dsODO dsPIC30F3013 $(CHECK16_DSODO_OBJS)

-include $(shell find $(CHECK16_BUILD) -name '*.d' 2>/dev/null)
