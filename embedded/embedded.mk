# embedded/embedded.mk -- the builtin (LAPACK-free) back end, the Cortex-M builds and
# their footprint budget, and the core tests on 32-bit ARM under emulation. Included
# by the top-level Makefile, whose variables it uses: CC, WARN, ALLCFLAGS, BUILD,
# TEST_SRC, CHECK_CFLAGS, CHECK_LIBS, REAL_DATA (tools/tools.mk).
#
#   make test-backends  the Check suites over the builtin back end (ring capacity 32
#                       and 3), and the agreement of both back ends (part of make test)
#   make embedded       Cortex-M4F and Cortex-M7 libraries, sizes, stack frames, budget
#   make test-arm       the core tests on arm-linux-gnueabihf under qemu-arm
#
# Neither embedded nor test-arm is part of make test: they install cross toolchains.

.PHONY: test-backends embedded test-arm

# The library without its back end: each build below adds the one it wants.
CORE_SRC := $(filter-out src/solve.c src/solve_builtin.c,$(wildcard src/*.c))
CORE_DEPS := $(CORE_SRC) src/solve.c src/solve_builtin.c src/internal.h include/axxb.h
EMB := $(BUILD)/embedded
REAL_DATA ?= ../shared/data/real
APT_INSTALL := DEBIAN_FRONTEND=noninteractive apt-get install -y -qq

# Installs the Debian packages $(1) unless all are installed; apt-get update first
# only when the package lists do not know them yet (a fresh machine).
define apt_need
	@dpkg -s $(1) >/dev/null 2>&1 || { echo "installing $(1)"; \
	  apt-cache show $(1) >/dev/null 2>&1 || apt-get update -qq; $(APT_INSTALL) $(1); }
endef

# ---- test-backends -------------------------------------------------------------------
# The rules for one machine, the host or the emulated ARM: $(1) output directory,
# $(2) C compiler, $(3) binutils prefix, $(4) name of the variable with Check's
# compiler and linker flags for that machine. They build:
#   check_builtin, check_builtin_cap3  the Check suites of test-c over the builtin
#                                      back end, linked without LAPACK: that they
#                                      link at all shows it needs nothing but libm
#                                      (cap3 also with AXXB_NO_AXIS_TURN,
#                                      AXXB_NO_STATUS_SENTENCES,
#                                      AXXB_NO_CHANGE_WATCH and
#                                      AXXB_NO_MODEL_ALLOWANCE, as the Cortex-M4F
#                                      is built)
#   check_lapack                       the same suites over LAPACK
#   backend_agree                      tests/backend_agree.c, which links the library
#                                      twice (it says why): over LAPACK from source and
#                                      over the builtin back end as one object whose
#                                      axxb_* symbols are renamed bi_axxb_*
define backend_tests
$(1)/check_builtin $(1)/check_builtin_cap3: $$(CORE_DEPS) $$(TEST_SRC) tests/testutil.h | $(1)/bi
	$(2) $$(ALLCFLAGS) $$(if $$(findstring cap3,$$@),-DAXXB_RING_CAP=3 -DAXXB_NO_AXIS_TURN \
	  -DAXXB_NO_STATUS_SENTENCES -DAXXB_NO_CHANGE_WATCH -DAXXB_NO_MODEL_ALLOWANCE) \
	  -Isrc -Itests \
	  $$(CORE_SRC) src/solve_builtin.c $$(TEST_SRC) -o $$@ $$($(4)) -lm

$(1)/check_lapack: $$(CORE_DEPS) $$(TEST_SRC) tests/testutil.h | $(1)/bi
	$(2) $$(ALLCFLAGS) -Isrc -Itests $$(CORE_SRC) src/solve.c $$(TEST_SRC) -o $$@ $$($(4)) \
	  -llapacke -llapack -lblas -lm

$(1)/bi/%.o: src/%.c src/internal.h include/axxb.h | $(1)/bi
	$(2) $$(ALLCFLAGS) -Isrc -c $$< -o $$@

$(1)/builtin_renamed.o: $$(patsubst src/%.c,$(1)/bi/%.o,$$(CORE_SRC) src/solve_builtin.c)
	$(3)ld -r -o $$@.all $$^
	$(3)nm -g --defined-only $$@.all | awk '$$$$3 ~ /^axxb_/ {print $$$$3, "bi_" $$$$3}' > $$@.syms
	$(3)objcopy --redefine-syms=$$@.syms $$@.all $$@

$(1)/backend_agree: tests/backend_agree.c $(1)/builtin_renamed.o $$(CORE_DEPS) tests/testutil.c \
		tests/testutil.h
	$(2) $$(ALLCFLAGS) -Isrc -Itests tests/backend_agree.c tests/testutil.c $$(CORE_SRC) \
	  src/solve.c $(1)/builtin_renamed.o -o $$@ $$($(4)) -llapacke -llapack -lblas -lm

$(1)/bi:
	mkdir -p $$@
endef
HOST_CHECK = $(CHECK_CFLAGS) $(CHECK_LIBS)
$(eval $(call backend_tests,$(EMB),$(CC),,HOST_CHECK))

# Streams of the seed's protocol (tools/axxb-sim), noise-free and with its default
# noise, both mounts, and one sampled at camera rate (many small motions a move).
SIM_ARGS_eih-exact := --mount eye-in-hand --rot-noise 0 --trans-noise 0
SIM_ARGS_eth-exact := --mount eye-to-hand --rot-noise 0 --trans-noise 0
SIM_ARGS_eih-noisy := --mount eye-in-hand
SIM_ARGS_eth-noisy := --mount eye-to-hand
SIM_ARGS_eih-substeps := --mount eye-in-hand --substeps 10
AGREE_STREAMS := $(patsubst SIM_ARGS_%,$(EMB)/sim-%.txt,$(sort $(filter SIM_ARGS_%,$(.VARIABLES))))

$(EMB)/sim-%.txt: $(BUILD)/axxb-sim | $(EMB)/bi
	$< --stations 1000 --seed 8 $(SIM_ARGS_$*) > $@

AGREE_FILES = $(AGREE_STREAMS) $(sort $(wildcard $(REAL_DATA)/*.txt))

test-backends: $(EMB)/check_builtin $(EMB)/check_builtin_cap3 $(EMB)/backend_agree $(AGREE_STREAMS)
	$(EMB)/check_builtin
	$(EMB)/check_builtin_cap3
	$(EMB)/backend_agree $(AGREE_FILES)

# ---- embedded: Cortex-M builds and their budget (embedded/budget.sh) ----------------
# As a firmware builds the sources: the builtin back end, -Os, and contract
# violations (AXXB_ASSERT) trapping into the HardFault handler instead of newlib's
# assert, which would print through stdio. A firmware with a fault handler of its own
# defines AXXB_ASSERT to call it.
ARM_PKGS := gcc-arm-none-eabi libnewlib-arm-none-eabi
ARM_TARGETS := cortex-m4 cortex-m7
# The Cortex-M4F computes doubles in software, and the whole library is 1.5 KB over
# its 32 KiB: its build leaves out the turn about a parallel axis (AXXB_NO_AXIS_TURN
# in axxb.h), the status sentences (AXXB_NO_STATUS_SENTENCES: axxb_strerror gives
# the token), the change watch (AXXB_NO_CHANGE_WATCH, axxb_estimate.stream_changes)
# and the residual test's allowance for the estimate's error (AXXB_NO_MODEL_ALLOWANCE),
# as check_builtin_cap3 does, which tests that configuration.
ARM_FLAGS_cortex-m4 := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 \
                       -DAXXB_NO_AXIS_TURN -DAXXB_NO_STATUS_SENTENCES -DAXXB_NO_CHANGE_WATCH \
                       -DAXXB_NO_MODEL_ALLOWANCE
ARM_FLAGS_cortex-m7 := -mcpu=cortex-m7 -mthumb -mfloat-abi=hard -mfpu=fpv5-d16
# Both leave out axxb_refine_batch (AXXB_NO_BATCH): a controller calibrates online and
# holds no recording for it.
FW_CFLAGS := $(WARN) -ffp-contract=off -Os -fstack-usage -fcallgraph-info=su \
             -ffunction-sections -fdata-sections \
             '-DAXXB_ASSERT(c)=((c) ? (void)0 : __builtin_trap())' -DAXXB_NO_TEST_HOOKS \
             -DAXXB_NO_BATCH \
             -Iinclude -Isrc
FW_SRC := $(CORE_SRC) src/solve_builtin.c

.PHONY: arm-none-eabi-toolchain
arm-none-eabi-toolchain:
	$(call apt_need,$(ARM_PKGS))

# $(1): target name (cortex-m4, cortex-m7).
define cortex_build
$(BUILD)/$(1)/obj/%.o: src/%.c src/internal.h include/axxb.h | $(BUILD)/$(1)/obj \
		arm-none-eabi-toolchain
	arm-none-eabi-gcc $$(ARM_FLAGS_$(1)) $$(FW_CFLAGS) -c $$< -o $$@

$(BUILD)/$(1)/libaxxb.a: $$(FW_SRC:src/%.c=$(BUILD)/$(1)/obj/%.o)
	rm -f $$@ && arm-none-eabi-ar rcs $$@ $$^

# image-axxb.elf and image-empty.elf: embedded/image.c with and without the library.
$(BUILD)/$(1)/image-%.elf: embedded/image.c $(BUILD)/$(1)/libaxxb.a | arm-none-eabi-toolchain
	arm-none-eabi-gcc $$(ARM_FLAGS_$(1)) $$(FW_CFLAGS) $$(if $$(filter empty,$$*),-DAXXB_EMPTY) \
	  --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections $$< $(BUILD)/$(1)/libaxxb.a -lm \
	  -o $$@

# sizes-default.o at the default ring capacity, sizes-N.o at capacity N.
$(BUILD)/$(1)/sizes-%.o: embedded/sizes.c include/axxb.h | $(BUILD)/$(1)/obj \
		arm-none-eabi-toolchain
	arm-none-eabi-gcc $$(ARM_FLAGS_$(1)) $$(FW_CFLAGS) \
	  $$(if $$(filter default,$$*),,-DAXXB_RING_CAP=$$*) -c $$< -o $$@

$(BUILD)/$(1)/obj:
	mkdir -p $$@
endef
$(foreach t,$(ARM_TARGETS),$(eval $(call cortex_build,$(t))))

embedded: $(foreach t,$(ARM_TARGETS),$(addprefix $(BUILD)/$(t)/,libaxxb.a sizes-default.o \
		sizes-8.o image-axxb.elf image-empty.elf))
	@ok=0; for t in $(ARM_TARGETS); do sh embedded/budget.sh $(BUILD)/$$t || ok=1; done; \
	if [ $$ok = 0 ]; then echo "embedded: every target within budget"; fi; exit $$ok

# ---- test-arm: the core tests on 32-bit ARM (armhf) under qemu-arm ------------------
# Built with Debian's cross compiler against Check and LAPACK for armhf, which come
# from Debian's multiarch (the armhf architecture is added to dpkg once). It runs the
# Check suites over both back ends and the agreement test: alignment, 32-bit size_t
# and long, and the ARM floating-point unit. When the packages cannot be had (no
# network, no armhf in the mirror) it says so and succeeds: nothing was tested.
ARMHF := $(BUILD)/armhf
ARMHF_PKGS := gcc-arm-linux-gnueabihf qemu-user check:armhf liblapacke-dev:armhf
ARMHF_CHECK = $(shell PKG_CONFIG_LIBDIR=/usr/lib/arm-linux-gnueabihf/pkgconfig \
                pkg-config --cflags --libs check 2>/dev/null)
$(eval $(call backend_tests,$(ARMHF),arm-linux-gnueabihf-gcc,arm-linux-gnueabihf-,ARMHF_CHECK))
# Emulation is ten times slower than the host: Check's per-test timeouts stretch too.
QEMU_RUN := CK_TIMEOUT_MULTIPLIER=10 qemu-arm

.PHONY: armhf-toolchain test-arm-run
armhf-toolchain:
	@dpkg --print-foreign-architectures | grep -qx armhf || { \
	  echo "adding the armhf architecture to dpkg"; \
	  dpkg --add-architecture armhf && apt-get update -qq; }
	$(call apt_need,$(ARMHF_PKGS))

test-arm:
	@$(MAKE) --no-print-directory armhf-toolchain || { \
	  echo "test-arm: SKIPPED, nothing tested: could not install $(ARMHF_PKGS)"; exit 0; }; \
	$(MAKE) --no-print-directory test-arm-run

test-arm-run: $(ARMHF)/check_lapack $(ARMHF)/check_builtin $(ARMHF)/check_builtin_cap3 \
		$(ARMHF)/backend_agree $(AGREE_STREAMS)
	$(QEMU_RUN) $(ARMHF)/check_lapack
	$(QEMU_RUN) $(ARMHF)/check_builtin
	$(QEMU_RUN) $(ARMHF)/check_builtin_cap3
	$(QEMU_RUN) $(ARMHF)/backend_agree $(AGREE_FILES)
