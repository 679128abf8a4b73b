/* Run the fuzz target over files (the saved corpus) without libFuzzer. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int main(int argc, char **argv)
{
    int done = 0;
    for (int i = 1; i < argc; i++) {
        FILE *f = fopen(argv[i], "rb");
        if (!f) {
            fprintf(stderr, "replay: cannot open %s\n", argv[i]);
            return 2;
        }
        static uint8_t buf[1 << 22];
        size_t n = fread(buf, 1, sizeof buf, f);
        fclose(f);
        /* a copy of exactly n bytes, so a read past the input is caught */
        uint8_t *copy = malloc(n ? n : 1);
        if (!copy) return 2;
        for (size_t k = 0; k < n; k++) copy[k] = buf[k];
        LLVMFuzzerTestOneInput(copy, n);
        free(copy);
        done++;
    }
    printf("replayed %d inputs\n", done);
    return 0;
}
