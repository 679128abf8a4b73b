/*
 * Ascending sorts of int64 ids (star indices, cell numbers, records).
 *
 * With working space as large as the array, an LSD radix sort on the bits
 * that differ between the least and the greatest value: two passes of at most
 * 10 bits for the ids of a million-star catalog, where a heapsort takes
 * 30-80 ns an id and the radix sort 3-7 from 100 ids on. Without the space,
 * or for short arrays, a sort in place. No allocation; the histogram takes
 * 4 KB of stack.
 */
#include <string.h>

#include "ss_mesh_internal.h"

/* Below this many ids insertion sort is the fastest (about 4 ns an id at 32, where radix takes 10-17). */
#define SS_SORT_SHORT (40)
#define SS_RADIX_BITS (10)

static void insertion(int64_t *a, int64_t n)
{
    for (int64_t i = 1; i < n; i++) {
        int64_t v = a[i], j = i - 1;
        while (j >= 0 && a[j] > v) {
            a[j + 1] = a[j];
            j--;
        }
        a[j + 1] = v;
    }
}

static void sift_ids(int64_t *a, int64_t start, int64_t end)
{
    int64_t root = start;
    while (2 * root + 1 <= end) {
        int64_t child = 2 * root + 1, sw = root;
        if (a[sw] < a[child]) sw = child;
        if (child + 1 <= end && a[sw] < a[child + 1]) sw = child + 1;
        if (sw == root) return;
        int64_t t = a[root];
        a[root] = a[sw];
        a[sw] = t;
        root = sw;
    }
}

/* In place: insertion for short arrays, else heapsort. */
static void sort_in_place(int64_t *a, int64_t n)
{
    if (n < SS_SORT_SHORT) {
        insertion(a, n);
        return;
    }
    for (int64_t start = (n - 2) / 2; start >= 0; start--) sift_ids(a, start, n - 1);
    for (int64_t end = n - 1; end > 0; end--) {
        int64_t t = a[0];
        a[0] = a[end];
        a[end] = t;
        sift_ids(a, 0, end - 1);
    }
}

/* Keys v - lo as unsigned, so any int64 values sort (negative ones too). The number of passes
 * minimises passes x (buckets + 2 n), with at most SS_RADIX_BITS bits a pass. */
static void radix(int64_t *a, int64_t n, int64_t *work)
{
    int64_t lo = a[0], hi = a[0];
    for (int64_t i = 1; i < n; i++) {
        lo = a[i] < lo ? a[i] : lo;
        hi = a[i] > hi ? a[i] : hi;
    }
    uint64_t span = (uint64_t)hi - (uint64_t)lo;
    int bits = 0;
    while (bits < 64 && (span >> bits)) bits++;
    if (bits == 0) return; /* all equal */
    int passes = 0;
    double best = 0.0;
    for (int p = (bits + SS_RADIX_BITS - 1) / SS_RADIX_BITS; p <= bits; p++) {
        int w = (bits + p - 1) / p;
        double cost = p * ((double)((uint32_t)1 << w) + 2.0 * (double)n);
        if (!passes || cost < best) {
            passes = p;
            best = cost;
        }
        if (w == 1) break;
    }
    int w = (bits + passes - 1) / passes;
    uint32_t count[1 << SS_RADIX_BITS];
    uint32_t buckets = (uint32_t)1 << w, mask = buckets - 1;
    int64_t *src = a, *dst = work;
#if defined(__GNUC__) || defined(__clang__)
    /* the work space is usually out of the caches (the caller's buffer past the list): asked for in
     * order, its lines arrive before the scatter writes them in random order (1e6 stars: a sorted
     * cone of 2,400 ids 22 -> 17 us, of 8,900 ids 72 -> 55 us) */
    for (int64_t i = 0; i < n; i += 8) __builtin_prefetch(work + i, 1, 3);
#endif
    for (int p = 0; p < passes; p++) {
        int shift = p * w;
        memset(count, 0, buckets * sizeof count[0]);
        for (int64_t i = 0; i < n; i++) count[(((uint64_t)src[i] - (uint64_t)lo) >> shift) & mask]++;
        uint32_t sum = 0;
        for (uint32_t b = 0; b < buckets; b++) {
            uint32_t c = count[b];
            count[b] = sum;
            sum += c;
        }
        for (int64_t i = 0; i < n; i++) {
            int64_t v = src[i];
            dst[count[(((uint64_t)v - (uint64_t)lo) >> shift) & mask]++] = v;
        }
        int64_t *t = src;
        src = dst;
        dst = t;
    }
    if (src != a) memcpy(a, src, (size_t)n * sizeof *a);
}

void ss_sort_ids(int64_t *a, int64_t n, int64_t room)
{
    /* the counts are 32-bit: longer arrays (never a cone's) take the sort in place */
    if (n < SS_SORT_SHORT || room - n < n || n > (int64_t)UINT32_MAX) sort_in_place(a, n);
    else radix(a, n, a + n);
}

void ss_merge_ids(int64_t *a, int64_t n_first, int64_t n, int64_t room)
{
    if (n_first <= 0 || n_first >= n || a[n_first - 1] <= a[n_first]) return; /* one run, or in order */
    if (room - n < n_first) {
        sort_in_place(a, n);
        return;
    }
    int64_t *work = a + n;
    memcpy(work, a, (size_t)n_first * sizeof *a);
    /* the first run from work, the second in place: the write position never passes the read one */
    int64_t i = 0, j = n_first, k = 0;
    while (i < n_first && j < n) a[k++] = work[i] <= a[j] ? work[i++] : a[j++];
    while (i < n_first) a[k++] = work[i++];
}
