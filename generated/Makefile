# Builds libtpv.a from the generated sources (``make shared`` also builds libtpv.so).
# Regenerate the sources with: tpv-sym codegen --out generated
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Wpedantic -Werror -O2
SRC = tpv_controller.c tpv_plant.c tpv_reference.c tpv_sampled.c tpv_allocation.c tpv_supervisor.c tpv_time_scaling.c
OBJ = $(SRC:.c=.o)

all: libtpv.a

libtpv.a: $(OBJ)
	$(AR) rcs $@ $(OBJ)

shared: libtpv.so

libtpv.so: $(SRC)
	$(CC) $(CFLAGS) -fPIC -shared -o $@ $(SRC) -lm

%.o: %.c
	$(CC) $(CFLAGS) -c -o $@ $<

clean:
	rm -f $(OBJ) libtpv.a libtpv.so

.PHONY: all shared clean
