/*
 * Columns of a results CSV read back (cosim/results.py CsvReader): the fields asked for of
 * each line parsed (doubles with strtod, which rounds correctly: the repr() the writer wrote
 * reads back as the same double; 64-bit integers exactly), the others skipped. A block of
 * lines at a time from a byte offset (pread: the file's own offset is left alone), so that a
 * reader holds only the block it parses and the values it keeps.
 */
#define _POSIX_C_SOURCE 200809L   /* pread() */
#include <errno.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#if defined(_WIN32)
#define EXPORT __declspec(dllexport)
#else
#include <unistd.h>
#define EXPORT __attribute__((visibility("default")))
#endif

enum { R_DOUBLE = 0, R_INT64 = 1, R_UINT64 = 2 };

#define IN_BYTES (1 << 20)

#if defined(_WIN32)
/* no pread: read from the offset with the file position of a duplicate */
#include <io.h>
static long read_at(int fd, char *buf, size_t n, long long off) {
    if (_lseeki64(fd, off, SEEK_SET) < 0) return -1;
    return _read(fd, buf, (unsigned)n);
}
#else
static long read_at(int fd, char *buf, size_t n, long long off) {
    long r;
    do r = (long)pread(fd, buf, n, (off_t)off); while (r < 0 && errno == EINTR);
    return r;
}
#endif

/* Fields want[0] < want[1] < ... (0 = time) of up to n_rows lines from byte `offset` into
 * outs[i] (row by row, as kinds[i] says). Returns the rows read (fewer at the end of the
 * file; -1 with errno on a read error, -2 on a field that is not a number); *next_offset:
 * where the next line starts. */
EXPORT long long cosim_csv_columns(int fd, long long offset, int n_want, const int *want,
                                   const int *kinds, void **outs, long long n_rows,
                                   long long *next_offset) {
    char *buf = malloc(IN_BYTES + 1);
    size_t have = 0;
    long long rows = 0, off = offset;
    int eof = 0;
    if (buf == NULL) { errno = ENOMEM; return -1; }
    while (rows < n_rows) {
        char *line, *nl;
        if (!eof && have < IN_BYTES) {
            long r = read_at(fd, buf + have, IN_BYTES - have, off + (long long)have);
            if (r < 0) { free(buf); return -1; }
            if (r == 0) eof = 1;
            have += (size_t)r;
        }
        line = buf;
        while (rows < n_rows && (nl = memchr(line, '\n', have - (size_t)(line - buf)))) {
            char *p = line;
            int field = 0, w;
            *nl = '\0';
            for (w = 0; w < n_want; w++) {
                char *end;
                while (field < want[w]) {       /* skip to the field */
                    char *c = memchr(p, ',', (size_t)(nl - p));
                    if (c == NULL) { free(buf); return -2; }
                    p = c + 1;
                    field++;
                }
                errno = 0;
                if (kinds[w] == R_DOUBLE)
                    ((double *)outs[w])[rows] = strtod(p, &end);
                else if (kinds[w] == R_INT64)
                    ((int64_t *)outs[w])[rows] = strtoll(p, &end, 10);
                else
                    ((uint64_t *)outs[w])[rows] = strtoull(p, &end, 10);
                if (end == p || (*end != ',' && *end != '\0')) { free(buf); return -2; }
            }
            rows++;
            line = nl + 1;
        }
        /* keep the partial last line; the consumed bytes move the offset on */
        {
            size_t used = (size_t)(line - buf);
            off += (long long)used;
            memmove(buf, line, have - used);
            have -= used;
        }
        if (eof || (have == IN_BYTES && rows < n_rows)) {
            if (have == IN_BYTES) { free(buf); errno = EOVERFLOW; return -1; }
            break;                            /* the end of the file */
        }
    }
    free(buf);
    *next_offset = off;
    return rows;
}
