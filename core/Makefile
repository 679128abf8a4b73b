# starsieve core: a static library, its C tests, the example and the fuzz target.
#   make            library + tests, run the tests
#   make SAN=1      the same under AddressSanitizer and UBSan
#   make examples   build/query_image (loads an image, prints a field's stars), build/identify (centroids to
#                   attitude), build/solve_pixels (a PGM frame's pixels to attitude)
#   make replay     the fuzz target over the saved corpus (add SAN=1)
#   make fuzz       libFuzzer run of FUZZ_SECONDS (needs clang)
#   make tsan       the thread test under ThreadSanitizer
#   make check      no writable static anywhere, and the stack bound of starsieve.h (tools/check_core.py)
CC ?= cc
CFLAGS ?= -O2
WARN = -std=c99 -Wall -Wextra -Werror -pedantic -Wshadow -Wdouble-promotion -Wcast-qual -Wstrict-prototypes \
       -Wmissing-prototypes
ifeq ($(SAN),1)
  CFLAGS = -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all
  LDFLAGS += -fsanitize=address,undefined
endif
BUILD ?= build
SRC = src/ss_mesh.c src/ss_cap.c src/ss_index.c src/ss_cellcap.c src/ss_exact.c src/ss_roll.c src/ss_lis.c src/ss_patterns.c src/ss_track.c src/ss_attitude.c src/ss_image.c src/ss_sort.c src/ss_status.c src/ss_camera.c src/ss_match.c src/ss_find.c src/ss_refit.c src/ss_solve.c src/ss_uncertainty.c src/ss_flight.c
OBJ = $(SRC:src/%.c=$(BUILD)/%.o)

all: test

$(BUILD)/%.o: src/%.c include/starsieve.h src/ss_mesh_internal.h src/ss_identify_internal.h src/ss_bytes_internal.h src/ss_crc_table.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -c $< -o $@

$(BUILD)/libstarsieve.a: $(OBJ)
	ar rcs $@ $^

$(BUILD)/t_starsieve: tests/t_starsieve.c $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc $< $(BUILD)/libstarsieve.a -lm $(LDFLAGS) -o $@

$(BUILD)/t_threads: tests/t_threads.c $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude $< $(BUILD)/libstarsieve.a -lm -lpthread $(LDFLAGS) -o $@

test: $(BUILD)/t_starsieve $(BUILD)/t_threads
	./$(BUILD)/t_starsieve
	./$(BUILD)/t_threads

TSAN_BUILD = build-tsan
tsan:
	@mkdir -p $(TSAN_BUILD)
	$(CC) $(WARN) -O1 -g -fsanitize=thread -Iinclude tests/t_threads.c $(SRC) -lm -lpthread -o $(TSAN_BUILD)/t_threads
	TSAN_OPTIONS=halt_on_error=1 ./$(TSAN_BUILD)/t_threads tests/data/nav_v45_pairs.img 8 2

# the stack bound stated in starsieve.h (SS_STACK_BYTES), checked over gcc's call graph
STACK_LIMIT = $(shell sed -n 's/^\#define SS_STACK_BYTES (\([0-9]*\)).*/\1/p' include/starsieve.h)
CHECK_BUILD = build-check
check:
	@mkdir -p $(CHECK_BUILD)
	cd $(CHECK_BUILD) && for f in $(SRC); do $(CC) $(WARN) -O2 -I../include -fcallgraph-info=su -c ../$$f || exit 1; done
	python3 tools/check_core.py $(CHECK_BUILD) --stack-limit $(STACK_LIMIT)

examples: $(BUILD)/query_image $(BUILD)/identify $(BUILD)/solve_pixels

$(BUILD)/query_image: examples/query_image.c examples/example_input.h $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude $< $(BUILD)/libstarsieve.a -lm $(LDFLAGS) -o $@

$(BUILD)/identify: examples/identify.c examples/example_input.h $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude $< $(BUILD)/libstarsieve.a -lm $(LDFLAGS) -o $@

$(BUILD)/solve_pixels: examples/solve_pixels.c examples/example_input.h $(BUILD)/libstarsieve.a
	$(CC) $(WARN) $(CFLAGS) -Iinclude $< $(BUILD)/libstarsieve.a -lm $(LDFLAGS) -o $@

# the fuzz target and its replay read images with the CRC check off, so that
# mutated inputs reach the layout checks and the queries behind it
FUZZ_DEFS = -DSS_FUZZING_IGNORE_CRC
$(BUILD)/replay: fuzz/replay.c fuzz/fuzz_image.c $(SRC) include/starsieve.h src/ss_mesh_internal.h src/ss_identify_internal.h src/ss_bytes_internal.h src/ss_crc_table.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(CFLAGS) $(FUZZ_DEFS) -Iinclude -Isrc fuzz/replay.c fuzz/fuzz_image.c $(SRC) -lm $(LDFLAGS) -o $@

$(BUILD)/replay_identify: fuzz/replay.c fuzz/fuzz_identify.c $(SRC) include/starsieve.h src/ss_mesh_internal.h src/ss_identify_internal.h src/ss_bytes_internal.h src/ss_crc_table.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc fuzz/replay.c fuzz/fuzz_identify.c $(SRC) -lm $(LDFLAGS) -o $@

$(BUILD)/replay_pixels: fuzz/replay.c fuzz/fuzz_pixels.c $(SRC) include/starsieve.h src/ss_mesh_internal.h src/ss_identify_internal.h src/ss_bytes_internal.h src/ss_crc_table.h
	@mkdir -p $(BUILD)
	$(CC) $(WARN) $(CFLAGS) -Iinclude -Isrc fuzz/replay.c fuzz/fuzz_pixels.c $(SRC) -lm $(LDFLAGS) -o $@

replay: $(BUILD)/replay $(BUILD)/replay_identify $(BUILD)/replay_pixels
	./$(BUILD)/replay fuzz/corpus/*
	./$(BUILD)/replay_identify fuzz/corpus_identify/*
	./$(BUILD)/replay_pixels fuzz/corpus_pixels/*

FUZZ_SECONDS ?= 60
FUZZ_IDENTIFY_SECONDS ?= 30
FUZZ_PIXELS_SECONDS ?= 30
FUZZ_BUILD = build-fuzz
fuzz:
	@mkdir -p $(FUZZ_BUILD)/corpus
	clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all $(FUZZ_DEFS) -Iinclude -Isrc \
	    fuzz/fuzz_image.c $(SRC) -lm -o $(FUZZ_BUILD)/fuzz_image
	./$(FUZZ_BUILD)/fuzz_image -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=1024 \
	    $(FUZZ_BUILD)/corpus fuzz/corpus
	@mkdir -p $(FUZZ_BUILD)/corpus_identify
	clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Iinclude -Isrc \
	    fuzz/fuzz_identify.c $(SRC) -lm -o $(FUZZ_BUILD)/fuzz_identify
	./$(FUZZ_BUILD)/fuzz_identify -max_total_time=$(FUZZ_IDENTIFY_SECONDS) -timeout=10 -rss_limit_mb=1024 \
	    -max_len=16512 $(FUZZ_BUILD)/corpus_identify fuzz/corpus_identify
	@mkdir -p $(FUZZ_BUILD)/corpus_pixels
	clang -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -Iinclude -Isrc \
	    fuzz/fuzz_pixels.c $(SRC) -lm -o $(FUZZ_BUILD)/fuzz_pixels
	./$(FUZZ_BUILD)/fuzz_pixels -max_total_time=$(FUZZ_PIXELS_SECONDS) -timeout=10 -rss_limit_mb=1024 \
	    -max_len=4096 $(FUZZ_BUILD)/corpus_pixels fuzz/corpus_pixels

clean:
	rm -rf $(BUILD) $(FUZZ_BUILD) $(TSAN_BUILD) $(CHECK_BUILD)

.PHONY: all test examples replay fuzz tsan check clean
