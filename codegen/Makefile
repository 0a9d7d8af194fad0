# Build the C code that `fxtsym generate` wrote into GEN (default ../generated):
#
#   make host        host static libraries   BUILD/host/{double,float}/libfxt.a
#   make m4f         Cortex-M4F float library BUILD/m4f/libfxt.a (+ .su stack usage files),
#                    then check-m4f
#   make check-m4f   the float library references only single-precision libm (no double
#                    helpers such as __aeabi_dadd/__aeabi_f2d, no tanh/exp/...)
#   make example     BUILD/host/example_{double,float} and BUILD/m4f/example.elf
#   make run         run the host examples;   make run-qemu   run the M4F example on QEMU
#   make all         host m4f example  (default)
#
#   make GEN=/path/to/generated BUILD=/tmp/fxt-build all
#
# The flags are the same as in fxtsym/codegen/build.py (used by the tests and bench.py).

GEN   ?= ../generated
BUILD ?= build
HERE  := $(dir $(abspath $(lastword $(MAKEFILE_LIST))))

ifeq ($(origin CC),default)
CC = gcc
endif
ifeq ($(origin AR),default)
AR = ar
endif
ARM_CC      ?= arm-none-eabi-gcc
ARM_AR      ?= arm-none-eabi-ar
ARM_NM      ?= arm-none-eabi-nm
ARM_OBJDUMP ?= arm-none-eabi-objdump
ARM_SIZE    ?= arm-none-eabi-size
QEMU        ?= qemu-system-arm

WARN        = -std=c99 -Wall -Wextra -Werror -pedantic -Wvla
HOST_CFLAGS ?= $(WARN) -O2
M4F_ARCH    = -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard
M4F_CFLAGS  ?= $(M4F_ARCH) $(WARN) -Wdouble-promotion -Wfloat-conversion -O2 -fno-math-errno \
               -ffunction-sections -fdata-sections
M4F_LDFLAGS = --specs=rdimon.specs -T $(HERE)qemu/mps2_an386.ld -Wl,--gc-sections

LIB_SRC = fxt.c fxt_kernels.c
HOST_PRECISIONS = double float

# single-precision libm functions the float library may call
SP_LIBM = acos|asin|atan|atan2|cos|sin|tan|cosh|sinh|tanh|acosh|asinh|atanh|exp|exp2|expm1|log|log10|log1p|log2|pow|sqrt|cbrt|fabs|fmin|fmax|fmod|floor|ceil|round|trunc|hypot|copysign|erf|erfc

.PHONY: all host m4f check-m4f example run run-qemu clean
.SECONDARY:

all: host m4f example

# ------------------------------------------------------------------ host
host: $(foreach p,$(HOST_PRECISIONS),$(BUILD)/host/$(p)/libfxt.a)

$(BUILD)/host/%/fxt.o: $(GEN)/%/fxt.c $(GEN)/%/fxt.h $(GEN)/%/fxt_kernels.h
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -I$(GEN)/$* -c $< -o $@

$(BUILD)/host/%/fxt_kernels.o: $(GEN)/%/fxt_kernels.c $(GEN)/%/fxt_kernels.h
	@mkdir -p $(@D)
	$(CC) $(HOST_CFLAGS) -I$(GEN)/$* -c $< -o $@

$(BUILD)/host/%/libfxt.a: $(BUILD)/host/%/fxt.o $(BUILD)/host/%/fxt_kernels.o
	rm -f $@
	$(AR) rcs $@ $^

$(BUILD)/host/example_%: $(HERE)example/main.c $(BUILD)/host/%/libfxt.a
	$(CC) $(HOST_CFLAGS) -I$(GEN)/$* $< $(BUILD)/host/$*/libfxt.a -lm -o $@

# ------------------------------------------------------------------ Cortex-M4F (float)
m4f: $(BUILD)/m4f/libfxt.a check-m4f

$(BUILD)/m4f/%.o: $(GEN)/float/%.c $(GEN)/float/fxt.h $(GEN)/float/fxt_kernels.h
	@mkdir -p $(@D)
	$(ARM_CC) $(M4F_CFLAGS) -fstack-usage -I$(GEN)/float -c $< -o $@

$(BUILD)/m4f/libfxt.a: $(BUILD)/m4f/fxt.o $(BUILD)/m4f/fxt_kernels.o
	rm -f $@
	$(ARM_AR) rcs $@ $^
	$(ARM_SIZE) $^

check-m4f: $(BUILD)/m4f/libfxt.a
	@$(ARM_NM) -u $< | awk 'NF == 2 { print $$2 }' | sort -u > $(BUILD)/m4f/undefined.txt
	@if grep -Ev '^(fxt_[A-Za-z0-9_]*|memset|memcpy|($(SP_LIBM))f)$$' $(BUILD)/m4f/undefined.txt; then \
	  echo "check-m4f: FAILED: the float library references the symbols above"; exit 1; fi
	@if $(ARM_OBJDUMP) -d $< | grep -E '__aeabi_(d[a-z]|f2d|d2f|[iu]2d|l2d|ul2d)|\.f64'; then \
	  echo "check-m4f: FAILED: double-precision code in the float library"; exit 1; fi
	@echo "check-m4f: OK, external references: $$(tr '\n' ' ' < $(BUILD)/m4f/undefined.txt)"

$(BUILD)/m4f/example.elf: $(HERE)example/main.c $(HERE)qemu/startup.c $(BUILD)/m4f/libfxt.a
	$(ARM_CC) $(M4F_CFLAGS) -I$(GEN)/float $(M4F_LDFLAGS) $(HERE)qemu/startup.c $< $(BUILD)/m4f/libfxt.a -lm -o $@

# ------------------------------------------------------------------ examples
example: $(foreach p,$(HOST_PRECISIONS),$(BUILD)/host/example_$(p)) $(BUILD)/m4f/example.elf

run: $(foreach p,$(HOST_PRECISIONS),$(BUILD)/host/example_$(p))
	@for p in $(HOST_PRECISIONS); do $(BUILD)/host/example_$$p || exit 1; done

run-qemu: $(BUILD)/m4f/example.elf
	$(QEMU) -M mps2-an386 -nographic -monitor none -serial none \
	  -semihosting-config enable=on,target=native -kernel $<

clean:
	rm -rf $(BUILD)
