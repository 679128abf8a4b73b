# starsieve core: a static library, its C tests and the example.
#   make            library + tests, run the tests
#   make SAN=1      the same under AddressSanitizer and UBSan
CC ?= cc
CFLAGS ?= -O2
WARN = -std=c99 -Wall -Wextra -Werror -pedantic
ifeq ($(SAN),1)
  CFLAGS = -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
  LDFLAGS += -fsanitize=address,undefined
endif
BUILD ?= build
SRC = src/ss_mesh.c src/ss_cap.c src/ss_index.c src/ss_status.c
OBJ = $(SRC:src/%.c=$(BUILD)/%.o)

all: test

$(BUILD)/%.o: src/%.c include/starsieve.h src/ss_mesh_internal.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -c $< -o $@

$(BUILD)/libstarsieve.a: $(OBJ)
	ar rcs $@ $^

$(BUILD)/t_starsieve: tests/t_starsieve.c $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc $< $(BUILD)/libstarsieve.a -lm $(LDFLAGS) -o $@

test: $(BUILD)/t_starsieve
	./$(BUILD)/t_starsieve

clean:
	rm -rf $(BUILD)

.PHONY: all test clean
