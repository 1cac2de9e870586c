/*
 * cosim's CSV rows in C: the recording's rows (cosim/native/loop.c copies them into a ring
 * of rows per value kind) formatted with the exact bytes of the Python writer
 * (cosim/results.py format_rows): each double as Python's repr() writes it (the shortest
 * digits that read back to the same double, the nearest to it among those; Python's layout
 * of digits, point and exponent), integers in decimal. Compiled with loop.c into one library
 * by cosim/native_loop.py; tests/test_master_recording.py holds both writers byte-equal.
 *
 * Shortest digits (cosim_repr): for a normal double x = m 2^e with 1e-21 <= |x| < 2^52 the
 * bounds of its rounding interval, scaled by 10^j to ~18 integer digits, are computed
 * exactly (a 64 x 128-bit product and a shift), and the digits dropped while a multiple of a
 * larger power of ten stays inside; other doubles (subnormals, very small or large ones) go
 * the slow exact way: snprintf's correctly rounded n digits for n = 1, 2, ..., the first that
 * strtod reads back.
 */
#define _POSIX_C_SOURCE 200809L   /* write() */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#if defined(_WIN32)
#include <io.h>
#define EXPORT __declspec(dllexport)
#define write _write
#else
#include <unistd.h>
#define EXPORT __attribute__((visibility("default")))
#endif

/* value kinds of the recording (the store's C types, cosim/fmu.py KIND_CTYPE) */
enum { T_DOUBLE = 0, T_FLOAT = 1, T_INT8 = 2, T_UINT8 = 3, T_INT16 = 4, T_UINT16 = 5,
       T_INT32 = 6, T_UINT32 = 7, T_INT64 = 8, T_UINT64 = 9 };

typedef struct {
    const char *base;         /* ring row 0 of the column's kind */
    size_t row_bytes;         /* one ring row of that kind */
    size_t offset;            /* the column's byte offset within a row */
    int type;                 /* T_* */
} CsvColumn;

static const uint64_t POW10[20] = {
    1ULL, 10ULL, 100ULL, 1000ULL, 10000ULL, 100000ULL, 1000000ULL, 10000000ULL,
    100000000ULL, 1000000000ULL, 10000000000ULL, 100000000000ULL, 1000000000000ULL,
    10000000000000ULL, 100000000000000ULL, 1000000000000000ULL, 10000000000000000ULL,
    100000000000000000ULL, 1000000000000000000ULL, 10000000000000000000ULL};

static const char DIGIT_PAIRS[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* the decimal digits of v into out (no sign, no terminator); returns their number */
static inline int put_digits(char *out, uint64_t v) {
    int n = 1, i;
    while (n < 20 && v >= POW10[n]) n++;
    i = n;
    while (v >= 100) {
        const char *two = DIGIT_PAIRS + 2 * (v % 100);
        v /= 100;
        out[--i] = two[1];
        out[--i] = two[0];
    }
    if (v >= 10) {
        out[--i] = DIGIT_PAIRS[2 * v + 1];
        out[--i] = DIGIT_PAIRS[2 * v];
    } else out[--i] = (char)('0' + v);
    return n;
}

/* n bytes (a few: no call to memcpy for them) */
static inline char *put_bytes(char *p, const char *src, int n) {
    int i;
    for (i = 0; i < n; i++) p[i] = src[i];
    return p + n;
}

/* Python's layout of digits d[0..n) (no trailing zeros) times 10^(decpt - n): exponent form
 * when decpt <= -4 or decpt > 16 ('1e-05', '1.5e+300', '1e+16'), else positional with at
 * least one digit after the point ('0.0001', '123.0', '1.5'). Returns the length. */
static int layout(char *out, int neg, const char *d, int n, int decpt) {
    char *p = out;
    int i;
    if (neg) *p++ = '-';
    if (decpt <= -4 || decpt > 16) {
        int x = decpt - 1, ax;
        *p++ = d[0];
        if (n > 1) {
            *p++ = '.';
            p = put_bytes(p, d + 1, n - 1);
        }
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        ax = x < 0 ? -x : x;
        if (ax >= 100) *p++ = (char)('0' + ax / 100);
        *p++ = (char)('0' + ax / 10 % 10);
        *p++ = (char)('0' + ax % 10);
    } else if (decpt <= 0) {
        *p++ = '0';
        *p++ = '.';
        for (i = 0; i < -decpt; i++) *p++ = '0';
        p = put_bytes(p, d, n);
    } else if (decpt >= n) {
        p = put_bytes(p, d, n);
        for (i = n; i < decpt; i++) *p++ = '0';
        *p++ = '.';
        *p++ = '0';
    } else {
        p = put_bytes(p, d, decpt);
        *p++ = '.';
        p = put_bytes(p, d + decpt, n - decpt);
    }
    return (int)(p - out);
}

/* The slow exact way: digits and decpt of the shortest correctly rounded %.*e that strtod
 * reads back as x (x > 0, finite). At a power of two the interval below x is half the one
 * above, so a rounding that falls out below may have its upper neighbour inside. */
static int slow_digits(double x, char *d, int *decpt) {
    char buf[40], alt[40];
    int n;
    for (n = 1; n <= 17; n++) {
        int len, k, e, nd = 0;
        char *s = buf;
        snprintf(buf, sizeof buf, "%.*e", n - 1, x);
        if (strtod(buf, NULL) != x) {
            int expo;
            if (frexp(x, &expo) != 0.5 || strtod(buf, NULL) > x) continue;
            /* the next n-digit decimal above: add one in the last place */
            strcpy(alt, buf);
            len = (int)(strchr(alt, 'e') - alt);
            for (k = len - 1; k >= 0; k--) {
                if (alt[k] == '.') continue;
                if (alt[k] < '9') { alt[k]++; break; }
                alt[k] = '0';
            }
            if (k < 0) {            /* 9.99e5 -> 10.00e5: written as 1.000e6 */
                e = atoi(alt + len + 1) + 1;
                alt[0] = '1';
                snprintf(alt + len, sizeof alt - (size_t)len, "e%d", e);
            }
            if (strtod(alt, NULL) != x) continue;
            s = alt;
        }
        for (k = 0; s[k] != 'e'; k++)
            if (s[k] != '.') d[nd++] = s[k];
        e = atoi(s + k + 1);
        while (nd > 1 && d[nd - 1] == '0') nd--;
        *decpt = e + 1;
        return nd;
    }
    return 0;                           /* not reached: 17 digits always read back */
}

#if defined(__SIZEOF_INT128__)
typedef unsigned __int128 u128;

/* 10^j for j = 0 .. 38 as (high, low) 64-bit halves */
static const uint64_t POW10_128[39][2] = {
    {0x0000000000000000ULL, 0x0000000000000001ULL},
    {0x0000000000000000ULL, 0x000000000000000aULL},
    {0x0000000000000000ULL, 0x0000000000000064ULL},
    {0x0000000000000000ULL, 0x00000000000003e8ULL},
    {0x0000000000000000ULL, 0x0000000000002710ULL},
    {0x0000000000000000ULL, 0x00000000000186a0ULL},
    {0x0000000000000000ULL, 0x00000000000f4240ULL},
    {0x0000000000000000ULL, 0x0000000000989680ULL},
    {0x0000000000000000ULL, 0x0000000005f5e100ULL},
    {0x0000000000000000ULL, 0x000000003b9aca00ULL},
    {0x0000000000000000ULL, 0x00000002540be400ULL},
    {0x0000000000000000ULL, 0x000000174876e800ULL},
    {0x0000000000000000ULL, 0x000000e8d4a51000ULL},
    {0x0000000000000000ULL, 0x000009184e72a000ULL},
    {0x0000000000000000ULL, 0x00005af3107a4000ULL},
    {0x0000000000000000ULL, 0x00038d7ea4c68000ULL},
    {0x0000000000000000ULL, 0x002386f26fc10000ULL},
    {0x0000000000000000ULL, 0x016345785d8a0000ULL},
    {0x0000000000000000ULL, 0x0de0b6b3a7640000ULL},
    {0x0000000000000000ULL, 0x8ac7230489e80000ULL},
    {0x0000000000000005ULL, 0x6bc75e2d63100000ULL},
    {0x0000000000000036ULL, 0x35c9adc5dea00000ULL},
    {0x000000000000021eULL, 0x19e0c9bab2400000ULL},
    {0x000000000000152dULL, 0x02c7e14af6800000ULL},
    {0x000000000000d3c2ULL, 0x1bcecceda1000000ULL},
    {0x0000000000084595ULL, 0x161401484a000000ULL},
    {0x000000000052b7d2ULL, 0xdcc80cd2e4000000ULL},
    {0x00000000033b2e3cULL, 0x9fd0803ce8000000ULL},
    {0x00000000204fce5eULL, 0x3e25026110000000ULL},
    {0x00000001431e0faeULL, 0x6d7217caa0000000ULL},
    {0x0000000c9f2c9cd0ULL, 0x4674edea40000000ULL},
    {0x0000007e37be2022ULL, 0xc0914b2680000000ULL},
    {0x000004ee2d6d415bULL, 0x85acef8100000000ULL},
    {0x0000314dc6448d93ULL, 0x38c15b0a00000000ULL},
    {0x0001ed09bead87c0ULL, 0x378d8e6400000000ULL},
    {0x0013426172c74d82ULL, 0x2b878fe800000000ULL},
    {0x00c097ce7bc90715ULL, 0xb34b9f1000000000ULL},
    {0x0785ee10d5da46d9ULL, 0x00f436a000000000ULL},
    {0x4b3b4ca85a86c47aULL, 0x098a224000000000ULL}};

/* floor(w / 2^sh) of the 192-bit w (w[0] least significant) for 3 <= sh < 128, known to
 * fit 64 bits; *rest: 0 if the remainder is 0, else 1 below a half, 2 at a half, 3 above */
static inline uint64_t shift_down(const uint64_t w[3], int sh, int *rest) {
    u128 r, half = (u128)1 << (sh - 1);
    uint64_t q;
    if (sh < 64) {
        q = (uint64_t)((((u128)w[1] << 64) | w[0]) >> sh);
        r = w[0] & ((1ULL << sh) - 1);
    } else {
        q = (uint64_t)((((u128)w[2] << 64) | w[1]) >> (sh - 64));
        uint64_t mask = sh == 64 ? 0 : (1ULL << (sh - 64)) - 1;
        r = ((u128)(w[1] & mask) << 64) | w[0];
    }
    *rest = r == 0 ? 0 : r < half ? 1 : r == half ? 2 : 3;
    return q;
}

static void mul_64_128(uint64_t a, u128 p, uint64_t w[3]) {
    u128 lo = (u128)a * (uint64_t)p, hi = (u128)a * (uint64_t)(p >> 64);
    u128 mid = (lo >> 64) + (uint64_t)hi;
    w[0] = (uint64_t)lo;
    w[1] = (uint64_t)mid;
    w[2] = (uint64_t)(hi >> 64) + (uint64_t)(mid >> 64);
}

/* digits of x = m 2^e (normal, e < 0) when 10^j fits 128 bits; 0 if it does not */
static int fast_digits(uint64_t m, int e, int lower_half, char *d, int *decpt) {
    u128 p;
    uint64_t w[3], xq, xt, lo, hi;
    int k, j, t, sh = 2 - e, rx, rl, rh, incl = (m & 1) == 0, nd;
    /* x in [2^E, 2^(E+1)): floor(log10 x) is k = floor(E log10 2) or k + 1 (78913 / 2^18
     * is log10 2 closely enough for |E| < 2600; >> of a negative int floors in gcc/clang) */
    k = ((e + 52) * 78913) >> 18;
    j = 17 - k;                 /* x 10^j in [1e17, 1e19) */
    if (j < 0 || j > 38 || sh >= 128) return 0;
    p = ((u128)POW10_128[j][0] << 64) | POW10_128[j][1];
    /* interval [(4m - 2 or 4m - 1) 2^(e-2), (4m + 2) 2^(e-2)], all times 10^j */
    mul_64_128(4 * m, p, w);
    xq = shift_down(w, sh, &rx);
    mul_64_128(4 * m + 2, p, w);
    hi = shift_down(w, sh, &rh);
    if (rh == 0 && !incl) hi--;
    mul_64_128(4 * m - (lower_half ? 1 : 2), p, w);
    lo = shift_down(w, sh, &rl);
    if (rl != 0 || !incl) lo++;
    /* the largest t with a multiple of 10^t in [lo, hi]; xt = floor(xq / 10^t) */
    t = 0;
    xt = xq;
    {
        uint64_t l = lo, h = hi;
        while (t < 19) {
            uint64_t l2 = l / 10 + (l % 10 != 0), h2 = h / 10;
            if (l2 > h2) break;
            l = l2;
            h = h2;
            xt /= 10;
            t++;
        }
    }
    {
        uint64_t pt = POW10[t], cd = xt * pt, a = xq - cd;
        int in_dn = cd >= lo, in_up = cd + pt <= hi && cd + pt >= cd, up;
        if (in_dn && in_up) {
            /* X' - cd = a + f (f = the fraction of x 10^j) against pt / 2 */
            uint64_t twice = 2 * a;
            if (twice + 2 <= pt) up = 0;
            else if (twice > pt) up = 1;
            else if (twice == pt) up = rx == 0 ? -1 : 1;
            else up = rx < 2 ? 0 : (rx == 2 ? -1 : 1);   /* twice + 1 == pt: f vs 1/2 */
            if (up < 0) up = (int)(xt & 1);             /* a tie: the even one */
        } else up = !in_dn;
        xt += (uint64_t)up;
    }
    nd = put_digits(d, xt);
    while (nd > 1 && d[nd - 1] == '0') { nd--; t++; }
    *decpt = nd + t - j;
    return nd;
}
#endif

/* repr(x) into out (at least 32 bytes); returns the length */
EXPORT int cosim_repr(double x, char *out) {
    uint64_t bits;
    int be, neg, nd = 0, decpt = 0;
    char d[24];
    memcpy(&bits, &x, sizeof bits);
    neg = (int)(bits >> 63);
    be = (int)(bits >> 52) & 0x7ff;
    if (be == 0x7ff) {
        if (bits & ((1ULL << 52) - 1)) { memcpy(out, "nan", 3); return 3; }
        if (neg) { memcpy(out, "-inf", 4); return 4; }
        memcpy(out, "inf", 3);
        return 3;
    }
    if ((bits << 1) == 0) {
        if (neg) { memcpy(out, "-0.0", 4); return 4; }
        memcpy(out, "0.0", 3);
        return 3;
    }
#if defined(__SIZEOF_INT128__)
    if (be > 0 && be < 1075) {
        uint64_t frac = bits & ((1ULL << 52) - 1);
        nd = fast_digits(frac | (1ULL << 52), be - 1075, frac == 0 && be > 1, d, &decpt);
    }
#endif
    if (nd == 0) nd = slow_digits(neg ? -x : x, d, &decpt);
    return layout(out, neg, d, nd, decpt);
}

#define put_u64 put_digits

static int put_i64(char *out, int64_t v) {
    if (v < 0) {
        out[0] = '-';
        return 1 + put_u64(out + 1, (uint64_t)0 - (uint64_t)v);
    }
    return put_u64(out, (uint64_t)v);
}

static int put_value(char *out, const char *p, int type) {
    switch (type) {
    case T_DOUBLE: { double v; memcpy(&v, p, sizeof v); return cosim_repr(v, out); }
    case T_FLOAT: { float v; memcpy(&v, p, sizeof v); return cosim_repr((double)v, out); }
    case T_INT8: return put_i64(out, *(const int8_t *)p);
    case T_UINT8: return put_u64(out, *(const uint8_t *)p);
    case T_INT16: { int16_t v; memcpy(&v, p, sizeof v); return put_i64(out, v); }
    case T_UINT16: { uint16_t v; memcpy(&v, p, sizeof v); return put_u64(out, v); }
    case T_INT32: { int32_t v; memcpy(&v, p, sizeof v); return put_i64(out, v); }
    case T_UINT32: { uint32_t v; memcpy(&v, p, sizeof v); return put_u64(out, v); }
    case T_INT64: { int64_t v; memcpy(&v, p, sizeof v); return put_i64(out, v); }
    case T_UINT64: { uint64_t v; memcpy(&v, p, sizeof v); return put_u64(out, v); }
    }
    return 0;
}

static int write_all(int fd, const char *buf, size_t n) {
    while (n > 0) {
        long w = (long)write(fd, buf, (unsigned)(n > (1u << 30) ? (1u << 30) : n));
        if (w < 0) {
            if (errno == EINTR) continue;
            return errno ? errno : EIO;
        }
        buf += w;
        n -= (size_t)w;
    }
    return 0;
}

#define OUT_BYTES (1 << 20)

typedef struct {
    uint64_t bits;
    int len;                   /* 0: none yet */
    char text[32];
} Last;

/* Rows row0 .. row0 + n_rows - 1 of the ring (slot = row % ring) as CSV lines appended to
 * fd: time t = start + (row dec) h, then the columns. Whole lines only go to write(), in
 * blocks of about OUT_BYTES. Returns 0, or the errno of the write that failed (*rows_out:
 * the rows whose bytes were all written). */
EXPORT int cosim_csv_rows(int fd, const CsvColumn *cols, int n_cols, long long row0,
                          long long n_rows, long long ring, long long dec, double start,
                          double h, long long *rows_out) {
    size_t cap = OUT_BYTES + (size_t)(n_cols + 1) * 40, used = 0;
    char *buf = malloc(cap);
    /* per column the last value's bytes and text: a value that did not change since the
     * row before (a parameter, a state at rest, a held output) is copied, not formatted */
    Last *last = calloc((size_t)(n_cols > 0 ? n_cols : 1), sizeof *last);
    long long r, done = 0;
    int err = 0;
    *rows_out = 0;
    if (buf == NULL || last == NULL) {
        free(buf);
        free(last);
        return ENOMEM;
    }
    for (r = row0; r < row0 + n_rows; r++) {
        long long slot = r % ring;
        int c;
        used += (size_t)cosim_repr(start + (double)(r * dec) * h, buf + used);
        for (c = 0; c < n_cols; c++) {
            const CsvColumn *col = &cols[c];
            const char *p = col->base + (size_t)slot * col->row_bytes + col->offset;
            Last *l = &last[c];
            uint64_t bits = 0;
            buf[used++] = ',';
            if (col->type == T_DOUBLE || col->type == T_FLOAT) {
                memcpy(&bits, p, col->type == T_DOUBLE ? 8 : 4);
                if (l->len && bits == l->bits) {
                    memcpy(buf + used, l->text, (size_t)l->len);
                    used += (size_t)l->len;
                    continue;
                }
                l->bits = bits;
                l->len = put_value(l->text, p, col->type);
                memcpy(buf + used, l->text, (size_t)l->len);
                used += (size_t)l->len;
                continue;
            }
            used += (size_t)put_value(buf + used, p, col->type);
        }
        buf[used++] = '\n';
        if (used >= OUT_BYTES) {
            if ((err = write_all(fd, buf, used)) != 0) break;
            done = r + 1 - row0;
            used = 0;
        }
    }
    if (!err && used) {
        err = write_all(fd, buf, used);
        if (!err) done = n_rows;
    } else if (!err) done = n_rows;
    free(buf);
    free(last);
    *rows_out = done;
    return err;
}

/* repr() of n doubles, each followed by '\n', into out (32 n bytes); returns the length
 * (for the tests against Python's repr) */
EXPORT long long cosim_repr_many(const double *x, long long n, char *out) {
    long long i, used = 0;
    for (i = 0; i < n; i++) {
        used += cosim_repr(x[i], out + used);
        out[used++] = '\n';
    }
    return used;
}
