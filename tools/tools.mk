# tools/tools.mk -- the programs of tools/ and what exercises them. Included by the
# top-level Makefile, whose variables it uses: CC, ALLCFLAGS, BUILD, LAPACK_LIBS,
# LIB_SRC. Programs here use the public API only (include/axxb.h, build/libaxxb.a).
#
#   make tools       build/axxb (the filter), build/axxb-sim (the generator),
#                    build/axxb-score (estimate vs a stream's reference)
#   make test-cli    the CLI tests (tests/cli/run.sh), bad inputs also under ASan+UBSan
#   make demo        simulate, calibrate, print the error against the truth
#   make fuzz        libFuzzer on the line parser and the push path, then on the batch
#                    refinement, FUZZ_SECONDS each
#   make bench-cli   throughput against the parse-only floor, and peak memory

.PHONY: tools test-cli demo fuzz bench-cli

TOOLS_HDR := include/axxb.h tools/stream.h tools/pose.h tools/args.h tools/recording.h
TOOLS_LIB := $(BUILD)/tools/stream.o $(BUILD)/tools/pose.o $(BUILD)/tools/args.o \
             $(BUILD)/tools/recording.o
TOOLS_BIN := $(BUILD)/axxb $(BUILD)/axxb-sim $(BUILD)/axxb-score
TOOLS_SRC := tools/stream.c tools/pose.c tools/args.c tools/recording.c

tools: $(TOOLS_BIN)

$(BUILD)/tools $(BUILD)/asan $(BUILD)/fuzz:
	mkdir -p $@

$(BUILD)/tools/%.o: tools/%.c $(TOOLS_HDR) | $(BUILD)/tools
	$(CC) $(ALLCFLAGS) -c $< -o $@

$(BUILD)/axxb $(BUILD)/axxb-sim $(BUILD)/axxb-score: $(BUILD)/%: $(BUILD)/tools/%.o \
		$(TOOLS_LIB) $(BUILD)/libaxxb.a
	$(CC) $(ALLCFLAGS) $^ -o $@ $(LAPACK_LIBS) -lm

# The floor reads lines and converts numbers with tools/stream.c and does nothing else.
$(BUILD)/parse_floor: bench/parse_floor.c $(BUILD)/tools/stream.o tools/stream.h
	$(CC) $(ALLCFLAGS) -Itools bench/parse_floor.c $(BUILD)/tools/stream.o -o $@

# axxb without the change watch (AXXB_NO_CHANGE_WATCH, as the Cortex-M4F builds the
# library): bench/change_bench.py's baseline. The whole program is built with it, as
# the define changes axxb_calib.
$(BUILD)/bench/axxb-nowatch: tools/axxb.c $(TOOLS_SRC) $(TOOLS_HDR) $(LIB_SRC) src/internal.h
	@mkdir -p $(@D)
	$(CC) $(ALLCFLAGS) -DAXXB_NO_CHANGE_WATCH -Isrc tools/axxb.c $(TOOLS_SRC) $(LIB_SRC) -o $@ \
	  $(LAPACK_LIBS) -lm

# ---- sanitizers: axxb and the library built together with ASan + UBSan ---------------
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer

$(BUILD)/asan/axxb: tools/axxb.c $(TOOLS_SRC) $(TOOLS_HDR) $(LIB_SRC) src/internal.h | $(BUILD)/asan
	$(CC) $(ALLCFLAGS) $(SAN_FLAGS) -Isrc tools/axxb.c $(TOOLS_SRC) $(LIB_SRC) -o $@ \
	  $(LAPACK_LIBS) -lm

# ---- tests ------------------------------------------------------------------------------
# ../shared/data/real beside the clone holds the real pose streams (not copied here).
REAL_DATA ?= ../shared/data/real

test-cli: tools $(BUILD)/asan/axxb
	BUILD=$(BUILD) REAL_DATA=$(REAL_DATA) sh tests/cli/run.sh

# ---- demo -------------------------------------------------------------------------------
DEMO_STATIONS ?= 2000
DEMO_SEED ?= 1

# deps first: on a fresh machine the library needs liblapacke-dev before it builds.
demo: deps
	$(MAKE) tools
	$(BUILD)/axxb-sim --stations $(DEMO_STATIONS) --seed $(DEMO_SEED) \
	  | tee $(BUILD)/demo-stream.txt | $(BUILD)/axxb > $(BUILD)/demo.jsonl; test $$? -le 1
	@$(BUILD)/axxb --format text $(BUILD)/demo-stream.txt | sed -n '/^summary/,$$p'
	$(BUILD)/axxb-score $(BUILD)/demo-stream.txt $(BUILD)/demo.jsonl

# ---- fuzzing ------------------------------------------------------------------------------
# libFuzzer from Debian's clang (installed here only if missing). The reader's line
# limit and chunk are made tiny so short inputs reach the long-line and refill paths.
FUZZ_SECONDS ?= 60
FUZZ_CC ?= clang
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
              -DSTREAM_MAX_LINE=128 -DSTREAM_CHUNK=32 -Iinclude -Itools -Isrc

$(BUILD)/fuzz/fuzz_stream: fuzz/fuzz_stream.c $(TOOLS_SRC) $(TOOLS_HDR) $(LIB_SRC) | $(BUILD)/fuzz
	@command -v $(FUZZ_CC) >/dev/null 2>&1 || { echo "installing clang"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang; }
	@echo 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n){(void)d;(void)n;return 0;}' \
	  > $(BUILD)/fuzz/probe.c; \
	$(FUZZ_CC) -fsanitize=fuzzer $(BUILD)/fuzz/probe.c -o $(BUILD)/fuzz/probe 2>/dev/null || { \
	  echo "installing libFuzzer (libclang-rt-dev)"; apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    libclang-rt-$$($(FUZZ_CC) -dumpversion | cut -d. -f1)-dev; }
	$(FUZZ_CC) $(FUZZ_FLAGS) fuzz/fuzz_stream.c tools/stream.c tools/pose.c $(LIB_SRC) -o $@ \
	  $(LAPACK_LIBS) -lm

# The batch refinement's target (fuzz/fuzz_batch.c) builds consistent chains from its
# bytes, so it needs no seeds; a sample takes up to 31 bytes.
$(BUILD)/fuzz/fuzz_batch: fuzz/fuzz_batch.c $(LIB_SRC) $(BUILD)/fuzz/fuzz_stream | $(BUILD)/fuzz
	$(FUZZ_CC) $(FUZZ_FLAGS) fuzz/fuzz_batch.c $(LIB_SRC) -o $@ $(LAPACK_LIBS) -lm

fuzz: $(BUILD)/fuzz/fuzz_stream $(BUILD)/fuzz/fuzz_batch
	mkdir -p $(BUILD)/fuzz/corpus $(BUILD)/fuzz/corpus-batch
	$(BUILD)/fuzz/fuzz_stream -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
	  -print_final_stats=1 $(BUILD)/fuzz/corpus fuzz/seeds
	$(BUILD)/fuzz/fuzz_batch -max_total_time=$(FUZZ_SECONDS) -max_len=8192 \
	  -print_final_stats=1 $(BUILD)/fuzz/corpus-batch

# ---- benchmark ------------------------------------------------------------------------------
bench-cli: tools $(BUILD)/parse_floor
	BUILD=$(BUILD) sh bench/cli_throughput.sh
