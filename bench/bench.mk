# bench/bench.mk -- every benchmark of bench/ and the seed paper's experiments. Included by
# the top-level Makefile, whose variables it uses: CC, ALLCFLAGS, BUILD, LAPACK_LIBS; and
# python/python.mk's `venv` target (.venv with numpy, cffi, OpenCV and the axxb package).
#
#   make bench        from scratch: the CLI throughput (make bench-cli), the cost of one
#                     push (bench/paper/push_cost.c), batch calibration against OpenCV
#                     (bench/python_batch.py; its N = 400 verdict's 24 extra recordings
#                     and the sampling check's BATCH_SAMPLING_SEEDS more cost OpenCV
#                     ~12 and ~40 minutes once, then come from the cache that
#                     bench-fused uses), Figures 2 and 3 and the real-experiment
#                     table of the seed paper (bench/paper/*.py); writes docs/RESULTS.md
#                     and docs/figures/*.png. About 5 minutes on 2 cores (limit: 20).
#   make bench-quick  the same at small sizes, into build/bench/quick/ (RESULTS.md and
#                     figures/ there; docs/ is left alone), in well under a minute
#   make bench-fused  the fused mode against OpenCV's five methods (bench/fused_bench.py,
#                     issue 3): output in build/bench/fused/, tables in docs/FUSED.md.
#                     Apart from make bench, which it would take past 20 minutes: the
#                     first run costs 17-75 minutes on 2 cores, by machine (OpenCV on
#                     500 streams of 200 samples, all pairs), later ones a few seconds, since OpenCV's
#                     results are cached in build/bench/opencv-cache.json (keyed by the
#                     exact inputs). make bench-quick runs it at its --quick size.
#   make bench-change  the fused mode's change watch on axxb-sim streams whose camera
#                     or target moves halfway, against the CLI built without it
#                     (bench/change_bench.py; docs/CHANGE.md), about 30 seconds
#   make bench-shift  the change watch on shifts of a few noise widths with no turn, and
#                     on unmoved streams whose rejections come in long runs (lagged
#                     cameras) (bench/shift_bench.py; docs/SHIFT.md), about 1.5 minutes
#   make bench-holdout  on each real image folder, how well each method's X predicts the
#                     images it was not given (bench/detect_holdout.py; table in
#                     docs/detect.md), a few seconds
#
# BATCH_SIZES, BATCH_OPENCV_MAX_N, BATCH_CV2_SECONDS, BATCH_SAMPLING_SEEDS and BENCH_SEEDS
# override the sizes.
# OpenCV's methods take O(N^2) time, so by default they stop at N = 400 (the output says
# what they would take at 1600, scaled from their times at 400; BATCH_OPENCV_MAX_N= runs
# them all).

.PHONY: bench bench-quick bench-fused bench-holdout bench-deps

BENCH_OUT   := $(BUILD)/bench/paper
BENCH_PY    ?= .venv/bin/python
MPL_PIN     := matplotlib==3.10.7
BATCH_SIZES ?= 25 100 400 1600
BATCH_OPENCV_MAX_N ?= 400
BATCH_CV2_SECONDS ?= 2
BATCH_SAMPLING_SEEDS ?= 75
BENCH_SEEDS ?= 50
PUSH_REPS   ?= 301
# bench/fused_bench.py's seeds per mount, and where it keeps OpenCV's results.
FUSED_SEEDS ?= 50
FUSED_CACHE ?= $(BUILD)/bench/opencv-cache.json

# .venv (python/python.mk) plus matplotlib, which only the figures need.
bench-deps: venv
	@$(BENCH_PY) -c "import matplotlib" 2>/dev/null || { echo "installing $(MPL_PIN) into .venv"; \
	  $(BENCH_PY) -m pip --disable-pip-version-check -q install $(MPL_PIN); }

$(BUILD)/bench/push_cost: bench/paper/push_cost.c $(BUILD)/libaxxb.a include/axxb.h
	@mkdir -p $(@D)
	$(CC) $(ALLCFLAGS) $< -o $@ $(BUILD)/libaxxb.a $(LAPACK_LIBS) -lm

# bench/fused_bench.py: $(1) output folder, $(2) folder of FUSED.md, $(3) quick flag or
# empty. Its exit status is kept in fused.rc, as the batch benchmark's is, so that a
# failing run still leaves the other benchmarks' output.
define run_fused
	@echo "== fused against OpenCV (bench/fused_bench.py)"
	@if $(BENCH_PY) -c "import axxb, cv2" 2>/dev/null; then \
	  $(BENCH_PY) bench/fused_bench.py $(if $(3),$(3),--seeds $(FUSED_SEEDS)) \
	    --cache $(FUSED_CACHE) --markdown $(2)/FUSED.md > $(1)/fused.txt 2>&1; \
	  echo $$? > $(1)/fused.rc; cat $(1)/fused.txt; \
	else echo "skipped: .venv has no axxb package or cv2" | tee $(1)/fused.txt; \
	  echo skipped > $(1)/fused.rc; fi
endef

# One recipe for both: $(1) output folder, $(2) docs folder, $(3) quick flag or empty.
# The timing benchmarks run one after another, before the experiments (which use both
# cores), so that nothing else runs beside them.
define run_bench
	rm -rf $(1) && mkdir -p $(1)
	date +%s > $(1)/started
	@echo "== CLI throughput (make bench-cli)"
	$(if $(3),BUILD=$(BUILD) N=20000 BIG=100000 RUNS=1 sh bench/cli_throughput.sh, \
	  $(MAKE) -s --no-print-directory bench-cli) > $(1)/cli.txt 2>&1; \
	  echo $$? > $(1)/cli.rc; cat $(1)/cli.txt
	@echo "== cost of one push (bench/paper/push_cost.c)"
	$(BUILD)/axxb-sim --stations 1000 --seed 1 > $(1)/push_stream.txt
	$(BUILD)/bench/push_cost $(1)/push_stream.txt $(if $(3),21,$(PUSH_REPS)) > $(1)/push.txt
	@cat $(1)/push.txt
	@echo "== batch calibration against OpenCV (bench/python_batch.py)"
	@if $(BENCH_PY) -c "import axxb, cv2" 2>/dev/null; then \
	  $(BENCH_PY) bench/python_batch.py \
	    $(if $(3),--sizes 25 100 --cv2-seconds 0.2 --repeats 5, \
	      --sizes $(BATCH_SIZES) --cv2-seconds $(BATCH_CV2_SECONDS) \
	      --sampling-seeds $(BATCH_SAMPLING_SEEDS) \
	      $(if $(BATCH_OPENCV_MAX_N),--opencv-max-n $(BATCH_OPENCV_MAX_N))) \
	    > $(1)/batch.txt 2>&1; echo $$? > $(1)/batch.rc; cat $(1)/batch.txt; \
	else echo "skipped: .venv has no axxb package or cv2" | tee $(1)/batch.txt; \
	  echo skipped > $(1)/batch.rc; fi
	@echo "== the seed paper's experiments (bench/paper)"
	BUILD=$(BUILD) BENCH_OUT=$(1) BENCH_DOCS=$(2) $(BENCH_PY) bench/paper/sweeps.py $(3) \
	  $(if $(3),,--seeds $(BENCH_SEEDS))
	BUILD=$(BUILD) BENCH_OUT=$(1) BENCH_DOCS=$(2) $(BENCH_PY) bench/paper/real.py $(3)
	BUILD=$(BUILD) BENCH_OUT=$(1) BENCH_DOCS=$(2) $(BENCH_PY) bench/paper/convergence.py $(3)
	BUILD=$(BUILD) BENCH_OUT=$(1) BENCH_DOCS=$(2) $(BENCH_PY) bench/paper/report.py $(3)
	$(if $(3),$(call run_fused,$(1),$(2),$(3)))
endef

bench: bench-deps lib tools $(BUILD)/parse_floor $(BUILD)/bench/push_cost
	rm -f docs/figures/*.png
	$(call run_bench,$(BENCH_OUT),docs,)

bench-quick: bench-deps lib tools $(BUILD)/parse_floor $(BUILD)/bench/push_cost
	$(call run_bench,$(BUILD)/bench/quick,$(BUILD)/bench/quick,--quick)

bench-fused: venv
	rm -rf $(BUILD)/bench/fused && mkdir -p $(BUILD)/bench/fused
	$(call run_fused,$(BUILD)/bench/fused,docs,)

# bench/scale_bench.py (issue 4): the unknown camera scale on VO-like streams beside OpenCV,
# tables in docs/SCALE.md, output in build/bench/scale/. About 2 minutes on 2 cores.
SCALE_SEEDS ?= 50
.PHONY: bench-scale
bench-scale: venv
	rm -rf $(BUILD)/bench/scale && mkdir -p $(BUILD)/bench/scale
	$(BENCH_PY) bench/scale_bench.py --seeds $(SCALE_SEEDS) --markdown docs/SCALE.md \
	  > $(BUILD)/bench/scale/scale.txt 2>&1; rc=$$?; cat $(BUILD)/bench/scale/scale.txt; exit $$rc

# bench/change_bench.py: the change watch, with and without (build/bench/axxb-nowatch,
# tools/tools.mk), on axxb-sim streams and on the real ones (REAL_DATA) moved likewise.
CHANGE_SEEDS ?= 20
.PHONY: bench-shift
bench-shift: tools
	$(BENCH_PY) bench/shift_bench.py --build $(BUILD) > docs/SHIFT.md.tmp && \
	  mv docs/SHIFT.md.tmp docs/SHIFT.md
	@cat docs/SHIFT.md

.PHONY: bench-change
bench-change: venv tools $(BUILD)/bench/axxb-nowatch
	$(BENCH_PY) bench/change_bench.py --seeds $(CHANGE_SEEDS) --build $(BUILD) \
	  --nowatch $(BUILD)/bench/axxb-nowatch --real $(REAL_DATA) > docs/CHANGE.md.tmp && \
	  mv docs/CHANGE.md.tmp docs/CHANGE.md
	@cat docs/CHANGE.md

bench-holdout: venv
	$(BENCH_PY) bench/detect_holdout.py
