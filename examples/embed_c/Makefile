# Software-in-the-loop program: generated controller (sampled, ZOH) on the generated plant (RK4).
GEN = ../../generated
CC ?= cc
CFLAGS ?= -std=c99 -Wall -Wextra -Wpedantic -Werror -O2
SRC = sil.c $(GEN)/tpv_controller.c $(GEN)/tpv_plant.c $(GEN)/tpv_reference.c

sil: $(SRC) $(GEN)/*.h
	$(CC) $(CFLAGS) -I$(GEN) -o $@ $(SRC) -lm

run: sil
	./sil --out sil_trajectory.csv

clean:
	rm -f sil sil_trajectory.csv

.PHONY: run clean
