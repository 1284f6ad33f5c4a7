# firmware/vmcu: the virtual dsPIC30F (docs/vmcu.md). Included by firmware/Makefile.
#
#   VMCU_OBJS               core, peripheral models and the control link's message codec
#   VMCU_NODE_OBJS          the same plus the node driver: what a firmware links to become a
#                           node of the bench engine (node_api.h, docs/engine.md)
#   VMCU_NODE_LDFLAGS       how a node shared object is linked
#   VMCU_BOARD_DSPID_OBJS   the dsPIC30F4012 device and the dsPID board around it
#   VMCU_BOARD_DSODO_OBJS   the dsPIC30F3013 device and the dsODO supervisor board
#   CPPFLAGS_vmcu           how vmcu sources (and firmware built against it) are compiled
#   $(BUILD)/nodes/probe.so the probe firmware as a node (Python tests, benchmark)
#   $(BUILD)/test_vmcu      C tests of the peripheral models on the 30F4012, in TESTS
#   $(BUILD)/test_vmcu3013  C tests of the 30F3013 device and its models, in TESTS
#
# The device headers and tables are generated: python firmware/vmcu/tools/gen_device.py
# firmware/vmcu/devices/p30f4012.sfr firmware/vmcu/devices/p30f3013.sfr (the Python tests
# check that they are up to date).
#
# The models, the core and the device/board files include no device header (only vmcu.h and
# periph.h), so one set of objects serves every device; -D__dsPIC30F4012__ matters only to
# the 4012 tests and the probe, which are firmware.
CPPFLAGS_vmcu := -Ivmcu -Ivmcu/include -Icommon -D__dsPIC30F4012__

VMCU_MODELS := core sfr irq inputs ports encoder timer icap qei adc mcpwm uart extint cnotify \
               oc i2c timing points reset
VMCU_MODEL_OBJS := $(VMCU_MODELS:%=$(BUILD)/obj/vmcu/%.o)
VMCU_OBJS := $(VMCU_MODEL_OBJS) $(BUILD)/obj/vmcu/requests.o
VMCU_BOARD_DSPID_OBJS := $(addprefix $(BUILD)/obj/vmcu/,dev_30f4012.o dev_30f4012_regs.o \
                         board_dspid.o)
VMCU_BOARD_DSODO_OBJS := $(addprefix $(BUILD)/obj/vmcu/,dev_30f3013.o dev_30f3013_regs.o \
                         board_dsodo.o)
# A firmware built as a node of the bench engine (node_api.h, docs/engine.md): the models, the
# request codec and the node driver; linked as a shared object that exports `vmcu_node` only.
VMCU_NODE_OBJS := $(VMCU_OBJS) $(BUILD)/obj/vmcu/node.o
VMCU_NODE_LDFLAGS := -shared -Wl,--version-script=$(CURDIR)/vmcu/node.map

# ------------------------------------------------------------------ a node's firmware
# A node's firmware objects (docs/vmcu.md "Time", "Watchdog and resets") are compiled a second
# time, into $(BUILD)/nodeobj, with the compiler's instrumentation: SanitizerCoverage's
# trace-pc at every basic block and ThreadSanitizer's at every load and store (volatile ones
# apart). The point compiler (tools/points.py) then writes the timing points inline into the
# assembly, with the costs of costs.toml (no TSan runtime is linked: points.c answers what is
# left). The objects are then linked into one relocatable object whose data sections are
# renamed fw_data, fw_data_rel, fw_data_rel_local and fw_bss, so that reset.c can restore
# them. In the sanitizer build the firmware keeps this instrumentation and gets UBSan (bounds,
# overflow, ...) but not ASan, which cannot be combined with TSan's instrumentation and, with
# its checks as calls, drops repeated checks of one address — the register accesses need
# every one; the vmcu, the engine and the tests around the firmware run under ASan+UBSan, and
# the firmware's own modules under ASan in their unit tests and the fuzz harnesses.
# Without auto-vectorization: one host instruction is then one operation of the firmware, as
# the point compiler's library charges count them (a packed pair of float products would be
# charged as one).
VMCU_ACCESS_FLAGS := -fsanitize=thread --param=tsan-instrument-func-entry-exit=0 \
                     --param=tsan-distinguish-volatile=1 -fno-tree-vectorize
# A division by zero is defined on the dsPIC: the math error trap, which the point compiler's
# check in front of every divide models (docs/vmcu.md "Traps"); UBSan's own check would
# abort the program before it, so the firmware is built without that one check.
ifeq ($(SAN),1)
VMCU_FW_SANFLAGS := -fsanitize=undefined -fno-sanitize=integer-divide-by-zero \
                    -fno-sanitize-recover=all -fno-omit-frame-pointer
endif
VMCU_POINT_FLAGS := -fsanitize-coverage=trace-pc $(VMCU_ACCESS_FLAGS)
VMCU_POINTS := vmcu/tools/points.py
VMCU_COSTS := vmcu/costs.toml
VMCU_FW_SECTIONS := --rename-section .data=fw_data --rename-section .data.rel=fw_data_rel \
                    --rename-section .data.rel.local=fw_data_rel_local \
                    --rename-section .bss=fw_bss
OBJCOPY ?= objcopy
READELF ?= readelf

# The built-in block and data costs, for the run-time side (timing.c's default cost table).
$(BUILD)/obj/vmcu/timing.o: CFLAGS += $(shell python3 $(VMCU_POINTS) --c-defines --costs $(VMCU_COSTS))
$(BUILD)/obj/vmcu/timing.o: $(VMCU_COSTS) $(VMCU_POINTS)
$(BUILD)/obj/vmcu/tests_timed/test_timed.o: CFLAGS += $(shell python3 $(VMCU_POINTS) --c-defines --costs $(VMCU_COSTS))

# $(call vmcu_points_compile,MODE,EXTRA): compile $< to assembly with the instrumentation,
# write the points (MODE timed: block and data points; zero: register accesses only) and
# assemble $@. The dependency file is named for $@.
define vmcu_points_compile
	@mkdir -p $(dir $@)
	$(HOSTCC) $(filter-out $(SANFLAGS),$(CFLAGS)) $(VMCU_FW_SANFLAGS) $(2) \
	    $(CPPFLAGS_$(firstword $(subst /, ,$<))) -MF $(@:.o=.d) -MT $@ -S $< -o $@.s
	python3 $(VMCU_POINTS) --mode $(1) --costs $(VMCU_COSTS) $@.s $@.p.s
	$(HOSTCC) -c $@.p.s -o $@
	@rm -f $@.s $@.p.s
endef

$(BUILD)/nodeobj/%.o: %.c $(VMCU_POINTS) $(VMCU_COSTS) vmcu/rules.mk
	$(call vmcu_points_compile,timed,$(VMCU_POINT_FLAGS))

# The zero-time build of a node (docs/vmcu.md "Time"): the same firmware compiled without
# block and data points, only its register accesses reaching the vmcu, into $(BUILD)/zeroobj,
# linked as $(BUILD)/nodes/zero/NAME.so with vmcu/zero_build.c (which makes it refuse the
# timed mode). The engine loads it for a zero-time node (hil/engine/process.py).
$(BUILD)/zeroobj/%.o: %.c $(VMCU_POINTS) $(VMCU_COSTS) vmcu/rules.mk
	$(call vmcu_points_compile,zero,$(VMCU_ACCESS_FLAGS))

# $(eval $(call vmcu_zero_node,NAME,NODE_FW_OBJS,BOARD_OBJS)): nodes/zero/NAME.so from the
# firmware objects a timed node of that name is made of ($(BUILD)/nodeobj/...; the generated
# configuration words are the same object in both).
define vmcu_zero_node
$(BUILD)/zeroobj/$(1).fw.o: $(patsubst $(BUILD)/nodeobj/%,$(BUILD)/zeroobj/%,\
                              $(filter-out %/config_words.o,$(2))) $(filter %/config_words.o,$(2))
	$$(vmcu_firmware_object)
$(BUILD)/nodes/zero/$(1).so: $(BUILD)/zeroobj/$(1).fw.o $(BUILD)/obj/vmcu/zero_build.o \
                             $(VMCU_NODE_OBJS) $(3) vmcu/node.map
	@mkdir -p $$(dir $$@)
	$$(HOSTCC) $$(LDFLAGS) $$(VMCU_NODE_LDFLAGS) $$(filter %.o,$$^) -o $$@ $$(LDLIBS)
PROGRAMS += $(BUILD)/nodes/zero/$(1).so
endef

# The configuration words of a firmware (tools/gen_config.py): <part>/config_bits.c.
$(BUILD)/nodeobj/%/config_words.c: %/config_bits.c vmcu/tools/gen_config.py
	@mkdir -p $(dir $@)
	python3 vmcu/tools/gen_config.py $< > $@.tmp && mv $@.tmp $@
$(BUILD)/nodeobj/%/config_words.o: $(BUILD)/nodeobj/%/config_words.c
	$(HOSTCC) $(CFLAGS) $(CPPFLAGS_vmcu) -c $< -o $@

# $(call vmcu_firmware_object): link the prerequisites into $@ with the renamed sections,
# and fail if any other writable section is left (a reset would not restore it).
define vmcu_firmware_object
	$(HOSTCC) -r -nostdlib $(filter %.o,$^) -o $@.r
	$(OBJCOPY) $(VMCU_FW_SECTIONS) $@.r $@
	@rm -f $@.r
	@left=$$($(READELF) -SW $@ | awk '$$0 ~ /\] / { sub(/.*\] +/, ""); n = $$1; f = ""; for (i = 2; i <= NF; i++) if ($$i ~ /^[WAXMSILOGTCxoEyp]+$$/ && $$i ~ /W/) f = $$i; if (f ~ /A/ && n !~ /^fw_/ && n !~ /^\.(init|fini|preinit)_array/ && n !~ /^\.data\.rel\.ro/) print n }'); \
	  if [ -n "$$left" ]; then echo "$@: writable sections a reset would not restore: $$left (add them to VMCU_FW_SECTIONS in vmcu/rules.mk)" >&2; rm -f $@; exit 1; fi
endef

# The probe is firmware: its main() is renamed like any firmware's.
$(BUILD)/nodeobj/vmcu/tests/probe_fw.o: CPPFLAGS_vmcu += -Dmain=vmcu_firmware_main
$(BUILD)/nodeobj/vmcu/tests/probe_config_words.c: vmcu/tests/probe_config_bits.c \
                                                  vmcu/tools/gen_config.py
	@mkdir -p $(dir $@)
	python3 vmcu/tools/gen_config.py $< > $@.tmp && mv $@.tmp $@
$(BUILD)/nodeobj/vmcu/tests/probe_config_words.o: $(BUILD)/nodeobj/vmcu/tests/probe_config_words.c
	$(HOSTCC) $(CFLAGS) $(CPPFLAGS_vmcu) -c $< -o $@
$(BUILD)/nodeobj/probe.fw.o: $(BUILD)/nodeobj/vmcu/tests/probe_fw.o \
                             $(BUILD)/nodeobj/vmcu/tests/probe_config_words.o
	$(vmcu_firmware_object)

VMCU_TEST_SRCS := $(filter-out vmcu/tests/probe_fw.c vmcu/tests/probe_config_bits.c,$(wildcard vmcu/tests/*.c))
VMCU_TEST_OBJS := $(VMCU_TEST_SRCS:%.c=$(BUILD)/obj/%.o)

# The C tests are firmware too where they use register names: their register accesses reach
# the vmcu through the point compiler's register points (zero mode: no block or data points).
$(BUILD)/obj/vmcu/tests/%.o: vmcu/tests/%.c $(VMCU_POINTS) $(VMCU_COSTS)
	$(call vmcu_points_compile,zero,$(VMCU_ACCESS_FLAGS))
$(BUILD)/obj/vmcu/tests3013/%.o: vmcu/tests3013/%.c $(VMCU_POINTS) $(VMCU_COSTS)
	$(call vmcu_points_compile,zero,$(VMCU_ACCESS_FLAGS))
$(BUILD)/obj/vmcu/tests_timed/%.o: vmcu/tests_timed/%.c $(VMCU_POINTS) $(VMCU_COSTS)
	$(call vmcu_points_compile,zero,$(VMCU_ACCESS_FLAGS))

$(BUILD)/test_vmcu: $(VMCU_TEST_OBJS) $(VMCU_MODEL_OBJS) $(VMCU_BOARD_DSPID_OBJS)
	$(HOSTCC) $(LDFLAGS) $^ -o $@ $(LDLIBS)

# The 30F3013 tests are firmware of that device (its header, its vectors); they share the
# test framework (vtest.o) and every model object with the 4012 tests.
VMCU3013_TEST_SRCS := $(wildcard vmcu/tests3013/*.c)
VMCU3013_TEST_OBJS := $(VMCU3013_TEST_SRCS:%.c=$(BUILD)/obj/%.o)
$(VMCU3013_TEST_OBJS): CPPFLAGS_vmcu := -Ivmcu -Ivmcu/include -Ivmcu/tests -Icommon \
                                        -D__dsPIC30F3013__

$(BUILD)/test_vmcu3013: $(VMCU3013_TEST_OBJS) $(BUILD)/obj/vmcu/tests/vtest.o $(VMCU_OBJS) \
                        $(VMCU_BOARD_DSODO_OBJS)
	$(HOSTCC) $(LDFLAGS) $^ -o $@ $(LDLIBS)

$(BUILD)/nodes/probe.so: $(BUILD)/nodeobj/probe.fw.o $(VMCU_NODE_OBJS) $(VMCU_BOARD_DSPID_OBJS) \
                         vmcu/node.map
	@mkdir -p $(dir $@)
	$(HOSTCC) $(LDFLAGS) $(VMCU_NODE_LDFLAGS) $(filter %.o,$^) -o $@ $(LDLIBS)

PROGRAMS += $(BUILD)/nodes/probe.so
TESTS += $(BUILD)/test_vmcu $(BUILD)/test_vmcu3013

# The timed mode, the watchdog and resets in place (tests_timed/): the firmware part is built
# as a node's is (timing points, resettable data), the driver part is plain.
$(BUILD)/obj/vmcu/tests_timed/%.o $(BUILD)/nodeobj/vmcu/tests_timed/%.o: \
    CPPFLAGS_vmcu += -Ivmcu/tests -Ivmcu/tests_timed
$(BUILD)/nodeobj/timed.fw.o: $(BUILD)/nodeobj/vmcu/tests_timed/timed_fw.o
	$(vmcu_firmware_object)
$(BUILD)/test_vmcu_timed: $(BUILD)/obj/vmcu/tests_timed/test_timed.o $(BUILD)/nodeobj/timed.fw.o \
                          $(BUILD)/obj/vmcu/tests/vtest.o $(VMCU_OBJS) $(VMCU_BOARD_DSPID_OBJS)
	$(HOSTCC) $(LDFLAGS) $^ -o $@ $(LDLIBS)
TESTS += $(BUILD)/test_vmcu_timed

# Speed (docs/vmcu.md "Speed"): the models call each other across files on every register
# access and event, so the optimised build compiles them with -O3 and links them with LTO
# (fat objects: a link without -flto, as other parts may do, still works). The firmware's own
# objects keep the common flags; the sanitizer build stays as it is.
ifneq ($(SAN),1)
VMCU_LTO := -O3 -flto=auto -ffat-lto-objects
$(VMCU_NODE_OBJS) $(VMCU_BOARD_DSPID_OBJS) $(VMCU_BOARD_DSODO_OBJS): CFLAGS += $(VMCU_LTO)
$(BUILD)/test_vmcu $(BUILD)/test_vmcu3013 $(BUILD)/nodes/%.so: LDFLAGS += $(VMCU_LTO)
endif
$(VMCU_NODE_OBJS) $(VMCU_BOARD_DSPID_OBJS) $(VMCU_BOARD_DSODO_OBJS) $(VMCU_TEST_OBJS) \
    $(VMCU3013_TEST_OBJS): vmcu/rules.mk
