# Programs in tools/ use the public API only (include/, build/libaxxb.a).
.PHONY: tools test-cli demo
tools:
test-cli:
demo: all
	$(BUILD)/example
