# Host build of the firmware, the virtual dsPIC30F and their tests.
#
#   make -C firmware            build everything into build/host (gcc, -Werror)
#   make -C firmware SAN=1      the same with ASan+UBSan into build/asan
#   make -C firmware test       build and run the C unit tests
#   make -C firmware xc16       build dsPID for a real dsPIC30F4012 with Microchip XC16
#   make -C firmware check16    compile the chips' sources with a 16-bit int (avr-gcc)
#   make -C firmware budget     RAM, stack and flash of dsPID and dsODO against their chips
#   make -C firmware -s list-programs   the programs `all` builds, one a line (the wheel's
#                               build step, setup.py, packages the engine and nodes among them)
#
# Each part adds its own rules in <part>/rules.mk.
ROOT := $(abspath ..)
SAN ?= 0
ifeq ($(SAN),1)
  BUILD ?= $(ROOT)/build/asan
  SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
  OPT := -O1 -g
else
  BUILD ?= $(ROOT)/build/host
  SANFLAGS :=
  OPT := -O2 -g
endif
HOSTCC ?= gcc
WARN := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes
CFLAGS := -std=c11 $(OPT) $(WARN) $(SANFLAGS) -fPIC -D_DEFAULT_SOURCE -MMD -MP
LDFLAGS := $(SANFLAGS)
LDLIBS := -lm

# Parts append to these.
PROGRAMS :=
TESTS :=

.PHONY: all test clean list-programs
all:

include common/rules.mk
-include vmcu/rules.mk
-include dspid/rules.mk
-include dsodo/rules.mk
-include fuzz/rules.mk
-include engine/rules.mk
-include check16/rules.mk

all: $(PROGRAMS) $(TESTS)

test: $(TESTS)
	@set -e; for t in $(TESTS); do echo "== $$t"; $$t; done

clean:
	rm -rf $(BUILD)

list-programs:
	@printf '%s\n' $(PROGRAMS)

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(dir $@)
	$(HOSTCC) $(CFLAGS) $(CPPFLAGS_$(firstword $(subst /, ,$<))) -c $< -o $@

-include $(shell find $(BUILD)/obj $(BUILD)/nodeobj $(BUILD)/zeroobj -name '*.d' 2>/dev/null)
