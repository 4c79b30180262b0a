# Embedded builds and the builtin back end. Targets: test-backends, embedded, test-arm.
.PHONY: test-backends embedded test-arm
test-backends:
