/* Complex numbers as a plain struct: portable to compilers without C99 <complex.h> (MSVC). */
#ifndef CPLX_H
#define CPLX_H

#include <math.h>

typedef struct { double re, im; } cplx;

static inline cplx c_make(double re, double im) { cplx z; z.re = re; z.im = im; return z; }
static inline cplx c_add(cplx a, cplx b) { return c_make(a.re + b.re, a.im + b.im); }
static inline cplx c_sub(cplx a, cplx b) { return c_make(a.re - b.re, a.im - b.im); }
static inline cplx c_mul(cplx a, cplx b) {
    return c_make(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}
static inline cplx c_scale(double s, cplx a) { return c_make(s * a.re, s * a.im); }
static inline cplx c_div(cplx a, cplx b) {
    double d = b.re * b.re + b.im * b.im;
    return c_make((a.re * b.re + a.im * b.im) / d, (a.im * b.re - a.re * b.im) / d);
}
static inline cplx c_exp(cplx a) {
    double e = exp(a.re);
    return c_make(e * cos(a.im), e * sin(a.im));
}
static inline double c_abs(cplx a) { return hypot(a.re, a.im); }

#endif
