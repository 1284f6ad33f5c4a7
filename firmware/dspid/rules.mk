# firmware/dspid: the dsPID motor-controller firmware (dsPIC30F4012), docs/dspid.md.
#
#   $(BUILD)/test_dspid   unit tests of the pure modules (no registers), in TESTS
#   $(BUILD)/nodes/dspid.so  the firmware on the virtual dsPIC30F, a node of the bench engine
#                         (once vmcu/rules.mk provides VMCU_NODE_OBJS and common/rules.mk
#                         PROTO_OBJS), in PROGRAMS
#   make -C firmware xc16 the same sources for a real dsPIC30F4012 with Microchip XC16
#                         (docs/xc16.md), into build/xc16/dspid.hex
CPPFLAGS_dspid := -Idspid -Icommon -Ivmcu/include -D__dsPIC30F4012__ -Dmain=vmcu_firmware_main

# Pure logic: no register access, unit-tested on the host.
DSPID_LOGIC := pid ramp speed current odometry
# Register-level drivers and the main loop.
DSPID_DRIVERS := main control commands pwm qei capture adc uart1 timebase heartbeat \
                 chip_select debug_table
DSPID_LOGIC_OBJS := $(DSPID_LOGIC:%=$(BUILD)/obj/dspid/%.o)
DSPID_OBJS := $(DSPID_LOGIC_OBJS) $(DSPID_DRIVERS:%=$(BUILD)/obj/dspid/%.o)

DSPID_TEST_SRCS := $(wildcard dspid/tests/*.c)
DSPID_TEST_OBJS := $(DSPID_TEST_SRCS:%.c=$(BUILD)/obj/%.o)
CPPFLAGS_dspid_tests := -Idspid -Idspid/tests -Icommon

# The tests have their own main(): compile them without the firmware's -Dmain and vmcu paths
# (the longer, more specific pattern wins over the generic one in firmware/Makefile).
$(BUILD)/obj/dspid/tests/%.o: dspid/tests/%.c
	@mkdir -p $(dir $@)
	$(HOSTCC) $(CFLAGS) $(CPPFLAGS_dspid_tests) -c $< -o $@

$(BUILD)/test_dspid: $(DSPID_TEST_OBJS) $(DSPID_LOGIC_OBJS)
	$(HOSTCC) $(LDFLAGS) $^ -o $@ $(LDLIBS)

TESTS += $(BUILD)/test_dspid

# The node needs the virtual dsPIC30F and the protocol library.
ifneq ($(strip $(VMCU_NODE_OBJS)),)
ifneq ($(strip $(PROTO_OBJS)),)
# The firmware as a node: its objects with timing points and resettable data (vmcu/rules.mk).
DSPID_NODE_FW_OBJS := $(patsubst $(BUILD)/obj/%,$(BUILD)/nodeobj/%,$(DSPID_OBJS) $(PROTO_OBJS)) \
                      $(BUILD)/nodeobj/dspid/config_words.o
$(BUILD)/nodeobj/dspid.fw.o: $(DSPID_NODE_FW_OBJS)
	$(vmcu_firmware_object)

$(BUILD)/nodes/dspid.so: $(BUILD)/nodeobj/dspid.fw.o $(VMCU_NODE_OBJS) $(VMCU_BOARD_DSPID_OBJS) \
                         vmcu/node.map
	@mkdir -p $(dir $@)
	$(HOSTCC) $(LDFLAGS) $(VMCU_NODE_LDFLAGS) $(filter %.o,$^) -o $@ $(LDLIBS)

PROGRAMS += $(BUILD)/nodes/dspid.so
$(eval $(call vmcu_zero_node,dspid,$(DSPID_NODE_FW_OBJS),$(VMCU_BOARD_DSPID_OBJS)))

# A board flashed with an older image (the bring-up station's `wrong_firmware` fault,
# docs/bringup.md): dspid.so with another version string, nothing else changed.
DSPID_OLD_VERSION := dsPID 0.9.0 dsPIC30F4012
$(BUILD)/nodeobj/dspid_v0_9/commands.o: dspid/commands.c dspid/version.h $(VMCU_POINTS) \
                                         $(VMCU_COSTS)
	$(call vmcu_points_compile,timed,$(VMCU_POINT_FLAGS) '-DDSPID_VERSION="$(DSPID_OLD_VERSION)"')
$(BUILD)/nodeobj/dspid_v0_9.fw.o: $(filter-out $(BUILD)/nodeobj/dspid/commands.o,$(DSPID_NODE_FW_OBJS)) \
                                  $(BUILD)/nodeobj/dspid_v0_9/commands.o
	$(vmcu_firmware_object)
$(BUILD)/nodes/dspid_v0_9.so: $(BUILD)/nodeobj/dspid_v0_9.fw.o $(VMCU_NODE_OBJS) \
                              $(VMCU_BOARD_DSPID_OBJS) vmcu/node.map
	@mkdir -p $(dir $@)
	$(HOSTCC) $(LDFLAGS) $(VMCU_NODE_LDFLAGS) $(filter %.o,$^) -o $@ $(LDLIBS)

PROGRAMS += $(BUILD)/nodes/dspid_v0_9.so
endif
endif

# ------------------------------------------------------------------ XC16 (real dsPIC30F4012)
XC16_CC ?= xc16-gcc
XC16_BIN2HEX ?= xc16-bin2hex
XC16_BUILD := $(ROOT)/build/xc16
# The same firmware sources, the protocol library's sources, and the configuration words
# (compiled only here). No vmcu include path: <xc.h> is Microchip's.
XC16_SRCS := $(DSPID_LOGIC:%=dspid/%.c) $(DSPID_DRIVERS:%=dspid/%.c) dspid/config_bits.c \
             $(patsubst $(BUILD)/obj/%.o,%.c,$(PROTO_OBJS))
XC16_CFLAGS := -mcpu=30F4012 -omf=elf -std=gnu99 -O1 -Wall -Wextra -Idspid -Icommon
# The least room the link must leave for the stack (make budget: dsPID's estimate is well
# below the RAM left, this is only the link's floor).
XC16_STACK_DSPID := 256
XC16_LDFLAGS := -mcpu=30F4012 -omf=elf \
                -Wl,--script=p30F4012.gld,--heap=0,--stack=$(XC16_STACK_DSPID) \
                -Wl,-Map=$(XC16_BUILD)/dspid.map,--report-mem

.PHONY: xc16
xc16:
	@command -v $(XC16_CC) >/dev/null 2>&1 || { \
	  echo "xc16: '$(XC16_CC)' not found. Install Microchip MPLAB XC16 (v1.50 or later) and put its bin/ on PATH, or run make xc16 XC16_CC=/opt/microchip/xc16/v2.10/bin/xc16-gcc XC16_BIN2HEX=/opt/microchip/xc16/v2.10/bin/xc16-bin2hex (docs/xc16.md)." >&2; \
	  exit 1; }
	@test -n "$(strip $(PROTO_OBJS))" || { echo "xc16: PROTO_OBJS is empty: the protocol library (common/rules.mk) is missing" >&2; exit 1; }
	@mkdir -p $(XC16_BUILD)
	$(XC16_CC) $(XC16_CFLAGS) $(XC16_SRCS) $(XC16_LDFLAGS) -o $(XC16_BUILD)/dspid.elf
	$(XC16_BIN2HEX) $(XC16_BUILD)/dspid.elf -omf=elf
	@echo "xc16: $(XC16_BUILD)/dspid.hex"
