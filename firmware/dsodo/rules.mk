# firmware/dsodo: the dsODO supervisor firmware (dsPIC30F3013), docs/dsodo.md.
#
#   $(BUILD)/test_dsodo      unit tests of the pure modules (no registers), in TESTS
#   $(BUILD)/nodes/dsodo.so  the firmware on the virtual dsPIC30F3013, a node of the bench
#                            engine (once vmcu/rules.mk provides VMCU_BOARD_DSODO_OBJS), in
#                            PROGRAMS
CPPFLAGS_dsodo := -Idsodo -Icommon -Ivmcu/include -D__dsPIC30F3013__ -Dmain=vmcu_firmware_main

# Pure logic: no register access, unit-tested on the host.
DSODO_LOGIC := odometry fieldmap nav sequencer tx_ring supervise
DSODO_LOGIC_OBJS := $(DSODO_LOGIC:%=$(BUILD)/obj/dsodo/%.o)

DSODO_TEST_SRCS := $(wildcard dsodo/tests/*.c)
DSODO_TEST_OBJS := $(DSODO_TEST_SRCS:%.c=$(BUILD)/obj/%.o)
# The tests use the common assert framework (firmware/common/tests/unit_test.h).
CPPFLAGS_dsodo_tests := -Idsodo -Idsodo/tests -Icommon -Icommon/tests

$(BUILD)/obj/dsodo/tests/%.o: dsodo/tests/%.c
	@mkdir -p $(dir $@)
	$(HOSTCC) $(CFLAGS) $(CPPFLAGS_dsodo_tests) -c $< -o $@

ifneq ($(strip $(DSODO_TEST_SRCS)),)
$(BUILD)/test_dsodo: $(DSODO_TEST_OBJS) $(DSODO_LOGIC_OBJS) $(BUILD)/obj/common/tests/unit_test.o \
                     $(BUILD)/obj/common/proto_codec.o
	$(HOSTCC) $(LDFLAGS) $^ -o $@ $(LDLIBS)

TESTS += $(BUILD)/test_dsodo
endif

# Register-level drivers and the main loop.
DSODO_DRIVERS := main timebase mc_bus motors robot telemetry i2c_slave commands debug_table
DSODO_OBJS := $(DSODO_LOGIC_OBJS) $(DSODO_DRIVERS:%=$(BUILD)/obj/dsodo/%.o)

# The node needs the virtual dsPIC30F3013 and the protocol library.
ifneq ($(strip $(VMCU_BOARD_DSODO_OBJS)),)
ifneq ($(strip $(PROTO_OBJS)),)
# The firmware as a node: its objects with timing points and resettable data (vmcu/rules.mk).
DSODO_NODE_FW_OBJS := $(patsubst $(BUILD)/obj/%,$(BUILD)/nodeobj/%,$(DSODO_OBJS) $(PROTO_OBJS)) \
                      $(BUILD)/nodeobj/dsodo/config_words.o
$(BUILD)/nodeobj/dsodo.fw.o: $(DSODO_NODE_FW_OBJS)
	$(vmcu_firmware_object)

$(BUILD)/nodes/dsodo.so: $(BUILD)/nodeobj/dsodo.fw.o $(VMCU_NODE_OBJS) $(VMCU_BOARD_DSODO_OBJS) \
                         vmcu/node.map
	@mkdir -p $(dir $@)
	$(HOSTCC) $(LDFLAGS) $(VMCU_NODE_LDFLAGS) $(filter %.o,$^) -o $@ $(LDLIBS)

PROGRAMS += $(BUILD)/nodes/dsodo.so
$(eval $(call vmcu_zero_node,dsodo,$(DSODO_NODE_FW_OBJS),$(VMCU_BOARD_DSODO_OBJS)))
endif
endif

# ------------------------------------------------------------------ XC16 (real dsPIC30F3013)
# make -C firmware xc16-dsodo: the same sources for the supervisor board (docs/xc16.md).
XC16_DSODO_SRCS := $(DSODO_LOGIC:%=dsodo/%.c) $(DSODO_DRIVERS:%=dsodo/%.c) dsodo/config_bits.c \
                   $(patsubst $(BUILD)/obj/%.o,%.c,$(PROTO_OBJS))
XC16_DSODO_CFLAGS := -mcpu=30F3013 -omf=elf -std=gnu99 -O1 -Wall -Wextra -Idsodo -Icommon
# The least room the link must leave for the stack: the budget's stack reserve (make budget:
# the worst-case estimate and its margin, docs/dsodo.md "Memory budget"), so the link fails as
# soon as static data grows into it.
XC16_STACK_DSODO := 236
XC16_DSODO_LDFLAGS := -mcpu=30F3013 -omf=elf \
                      -Wl,--script=p30F3013.gld,--heap=0,--stack=$(XC16_STACK_DSODO) \
                      -Wl,-Map=$(ROOT)/build/xc16/dsodo.map,--report-mem -lm

.PHONY: xc16-dsodo
xc16-dsodo:
	@command -v $(XC16_CC) >/dev/null 2>&1 || { \
	  echo "xc16-dsodo: '$(XC16_CC)' not found. Install Microchip MPLAB XC16 (v1.50 or later) and put its bin/ on PATH, or pass XC16_CC=... XC16_BIN2HEX=... (docs/xc16.md)." >&2; \
	  exit 1; }
	@mkdir -p $(ROOT)/build/xc16
	$(XC16_CC) $(XC16_DSODO_CFLAGS) $(XC16_DSODO_SRCS) $(XC16_DSODO_LDFLAGS) -o $(ROOT)/build/xc16/dsodo.elf
	$(XC16_BIN2HEX) $(ROOT)/build/xc16/dsodo.elf -omf=elf
	@echo "xc16-dsodo: $(ROOT)/build/xc16/dsodo.hex"
