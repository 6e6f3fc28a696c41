/* wcon_units.c — parser for WCON unit expressions (spec section "Units").
 *
 * Grammar (whitespace allowed between tokens):
 *   unit    := "" | temperature | expr
 *   expr    := product ('/' product)*          left-associative: a/b/c = a/(b*c)
 *   product := power (('*' | whitespace) power)*
 *   power   := primary ['^' ['+'|'-'] integer]
 *   primary := number | word | '(' expr ')'
 * '*' binds tighter than '/', so "m/s*s" is m/(s*s) (as in the Tracker Commons Scala reader).
 * Words are an optional SI prefix (c m u µ μ n k M G, or centi milli micro nano kilo mega giga)
 * and a base unit; abbreviated and full forms must not be mixed ("ms", "milliseconds" are
 * fine, "msecond", "millis" are not). Full names may be plural. Capitalisation matters
 * ("Mm" is megametre). Temperatures (C, F, K, celsius, centigrade, fahrenheit, kelvin, and
 * the capitalised full names) must stand alone: they are affine, not scale factors.
 * Besides the spec's table we accept "ft"/"foot"/"feet", "hr" and "deg", which the
 * conformance files use.
 */
#include "io/wcon_units_priv.h"

#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WCON_PI 3.14159265358979323846

typedef struct {
    const char *s; /* whole string */
    size_t pos;
    char *why;
    size_t whylen;
    int failed;
    int depth; /* parentheses open: each level is a C stack frame, so it is capped */
} uparser;

/* Deepest nesting of parentheses accepted: a real unit has one or two levels; without a cap a
 * file with 50,000 '(' overflowed the stack. */
#define UNIT_MAX_DEPTH 32
/* Largest |power of ten| and |dimension exponent| a unit may reach: real ones stay in single
 * digits; the cap keeps repeated powers ("((m^64)^64)^64") from overflowing int. */
#define UNIT_MAX_E10 10000
#define UNIT_MAX_DIM 1000

static void fail(uparser *p, const char *fmt, const char *arg) {
    if (p->failed) return;
    p->failed = 1;
    if (p->why && p->whylen) snprintf(p->why, p->whylen, fmt, arg);
}

static io_wcon_unit unit_one(void) {
    io_wcon_unit u;
    memset(&u, 0, sizeof u);
    u.mant = 1.0;
    return u;
}

static io_wcon_unit mk(double mant, int e10, int len, int tim, int ang) {
    io_wcon_unit u = unit_one();
    u.mant = mant;
    u.e10 = e10;
    u.dim_len = len;
    u.dim_time = tim;
    u.dim_angle = ang;
    return u;
}

static io_wcon_unit umul(io_wcon_unit a, io_wcon_unit b) {
    a.mant *= b.mant;
    a.e10 += b.e10;
    a.dim_len += b.dim_len;
    a.dim_time += b.dim_time;
    a.dim_angle += b.dim_angle;
    return a;
}

static io_wcon_unit udiv(io_wcon_unit a, io_wcon_unit b) {
    a.mant /= b.mant;
    a.e10 -= b.e10;
    a.dim_len -= b.dim_len;
    a.dim_time -= b.dim_time;
    a.dim_angle -= b.dim_angle;
    return a;
}

static io_wcon_unit upow(io_wcon_unit a, int n) {
    io_wcon_unit r = unit_one();
    int m = n < 0 ? -n : n;
    for (int i = 0; i < m; i++) r = umul(r, a);
    return n < 0 ? udiv(unit_one(), r) : r;
}

/* ---- words --------------------------------------------------------------------------- */

typedef struct {
    const char *name;
    double mant;
    int e10, len, tim, ang;
} base_unit;

/* Abbreviated base units (take abbreviated prefixes). "min" is listed, so "min" is a minute,
 * not a milli-inch. */
static const base_unit short_bases[] = {
    {"s", 1, 0, 0, 1, 0},     {"sec", 1, 0, 0, 1, 0},   {"min", 60, 0, 0, 1, 0},
    {"h", 3600, 0, 0, 1, 0},  {"hr", 3600, 0, 0, 1, 0}, {"d", 86400, 0, 0, 1, 0},
    {"m", 1, 0, 1, 0, 0},     {"in", 254, -4, 1, 0, 0}, {"ft", 3048, -4, 1, 0, 0},
    {"rad", 1, 0, 0, 0, 1},   {"r", 1, 0, 0, 0, 1},     {"deg", WCON_PI / 180, 0, 0, 0, 1},
};

/* Full names, singular and plural (take full prefixes). */
static const base_unit long_bases[] = {
    {"second", 1, 0, 0, 1, 0},       {"seconds", 1, 0, 0, 1, 0},
    {"minute", 60, 0, 0, 1, 0},      {"minutes", 60, 0, 0, 1, 0},
    {"hour", 3600, 0, 0, 1, 0},      {"hours", 3600, 0, 0, 1, 0},
    {"day", 86400, 0, 0, 1, 0},      {"days", 86400, 0, 0, 1, 0},
    {"metre", 1, 0, 1, 0, 0},        {"metres", 1, 0, 1, 0, 0},
    {"meter", 1, 0, 1, 0, 0},        {"meters", 1, 0, 1, 0, 0},
    {"inch", 254, -4, 1, 0, 0},      {"inches", 254, -4, 1, 0, 0},
    {"foot", 3048, -4, 1, 0, 0},     {"feet", 3048, -4, 1, 0, 0},
    {"radian", 1, 0, 0, 0, 1},       {"radians", 1, 0, 0, 0, 1},
    {"degree", WCON_PI / 180, 0, 0, 0, 1}, {"degrees", WCON_PI / 180, 0, 0, 0, 1},
};

/* Whole words that take no prefix. */
static const base_unit special_words[] = {
    {"micron", 1, -6, 1, 0, 0}, {"microns", 1, -6, 1, 0, 0},
    {"%", 1, -2, 0, 0, 0},      {"percent", 1, -2, 0, 0, 0},
};

typedef struct {
    const char *name;
    int e10;
} prefix;

static const prefix short_prefixes[] = {
    {"c", -2}, {"m", -3}, {"u", -6}, {"\xC2\xB5", -6}, {"\xCE\xBC", -6},
    {"n", -9}, {"k", 3},  {"M", 6},  {"G", 9},
};
static const prefix long_prefixes[] = {
    {"centi", -2}, {"milli", -3}, {"micro", -6}, {"nano", -9},
    {"kilo", 3},   {"mega", 6},   {"giga", 9},
};

#define NELEM(a) (sizeof(a) / sizeof((a)[0]))

static const base_unit *find_base(const base_unit *tab, size_t n, const char *w, size_t len) {
    for (size_t i = 0; i < n; i++)
        if (strlen(tab[i].name) == len && memcmp(tab[i].name, w, len) == 0) return &tab[i];
    return NULL;
}

/* Prefix + base from the given tables; returns 1 and fills u on a match. */
static int split_match(const prefix *pt, size_t np, const base_unit *bt, size_t nb, const char *w,
                       size_t len, io_wcon_unit *u) {
    for (size_t i = 0; i < np; i++) {
        size_t pl = strlen(pt[i].name);
        if (pl >= len || memcmp(pt[i].name, w, pl) != 0) continue;
        const base_unit *b = find_base(bt, nb, w + pl, len - pl);
        if (b) {
            *u = mk(b->mant, b->e10 + pt[i].e10, b->len, b->tim, b->ang);
            return 1;
        }
    }
    return 0;
}

static int resolve_word(uparser *p, const char *w, size_t len, io_wcon_unit *u) {
    const base_unit *b;
    if ((b = find_base(special_words, NELEM(special_words), w, len)) ||
        (b = find_base(short_bases, NELEM(short_bases), w, len)) ||
        (b = find_base(long_bases, NELEM(long_bases), w, len))) {
        *u = mk(b->mant, b->e10, b->len, b->tim, b->ang);
        return 0;
    }
    if (split_match(long_prefixes, NELEM(long_prefixes), long_bases, NELEM(long_bases), w, len, u))
        return 0;
    if (split_match(short_prefixes, NELEM(short_prefixes), short_bases, NELEM(short_bases), w, len, u))
        return 0;
    char word[64];
    size_t wl = len < sizeof word - 1 ? len : sizeof word - 1;
    memcpy(word, w, wl);
    word[wl] = 0;
    io_wcon_unit dummy;
    if (split_match(long_prefixes, NELEM(long_prefixes), short_bases, NELEM(short_bases), w, len, &dummy) ||
        split_match(short_prefixes, NELEM(short_prefixes), long_bases, NELEM(long_bases), w, len, &dummy)) {
        fail(p, "'%s' mixes an abbreviated and a full name", word);
        return -1;
    }
    if ((len == 1 && strchr("CFK", w[0])) || strcmp(word, "celsius") == 0 ||
        strcmp(word, "fahrenheit") == 0 || strcmp(word, "kelvin") == 0) {
        fail(p, "temperature '%s' cannot be part of a compound unit", word);
        return -1;
    }
    fail(p, "unknown unit '%s'", word);
    return -1;
}

/* ---- tokens ---------------------------------------------------------------------------- */

static int is_word_start(const char *s) {
    unsigned char c = (unsigned char)s[0];
    if (isalpha(c) || c == '%') return 1;
    if (c == 0xC2 && (unsigned char)s[1] == 0xB5) return 2;
    if (c == 0xCE && (unsigned char)s[1] == 0xBC) return 2;
    return 0;
}

static int skip_ws(uparser *p) {
    size_t start = p->pos;
    while (p->s[p->pos] && isspace((unsigned char)p->s[p->pos])) p->pos++;
    return p->pos != start;
}

/* A decimal number, kept exact as digits * 10^e when the digits fit in 2^53. */
static int parse_number(uparser *p, io_wcon_unit *u) {
    const char *s = p->s + p->pos;
    size_t i = 0;
    uint64_t d = 0;
    int exact = 1, e = 0, any = 0;
    while (isdigit((unsigned char)s[i])) {
        if (d < (UINT64_C(1) << 53) / 10) d = d * 10 + (uint64_t)(s[i] - '0');
        else exact = 0;
        i++;
        any = 1;
    }
    if (s[i] == '.') {
        i++;
        while (isdigit((unsigned char)s[i])) {
            if (d < (UINT64_C(1) << 53) / 10) {
                d = d * 10 + (uint64_t)(s[i] - '0');
                e--;
            } else if (s[i] != '0') {
                exact = 0;
            }
            i++;
            any = 1;
        }
    }
    if (!any) {
        fail(p, "bad number in '%s'", p->s);
        return -1;
    }
    if ((s[i] == 'e' || s[i] == 'E') &&
        (isdigit((unsigned char)s[i + 1]) ||
         ((s[i + 1] == '-' || s[i + 1] == '+') && isdigit((unsigned char)s[i + 2])))) {
        i++;
        int sign = 1;
        if (s[i] == '-' || s[i] == '+') sign = s[i++] == '-' ? -1 : 1;
        int x = 0;
        while (isdigit((unsigned char)s[i])) {
            if (x < 10000) x = x * 10 + (s[i] - '0');
            i++;
        }
        e += sign * x;
    }
    char buf[128];
    size_t n = i < sizeof buf - 1 ? i : sizeof buf - 1;
    memcpy(buf, s, n);
    buf[n] = 0;
    p->pos += i;
    *u = unit_one();
    if (exact && d != 0) {
        while (d % 10 == 0) {
            d /= 10;
            e++;
        }
        u->mant = (double)d;
        u->e10 = e;
    } else {
        u->mant = strtod(buf, NULL);
    }
    if (!(u->mant > 0) || !isfinite(u->mant) || e > 300 || e < -300) {
        fail(p, "factor '%s' must be a positive finite number", buf);
        return -1;
    }
    return 0;
}

static int parse_expr(uparser *p, io_wcon_unit *u);

/* Refuse a unit whose exponents have grown past any real unit's (see UNIT_MAX_E10). */
static int check_range(uparser *p, const io_wcon_unit *u) {
    if (abs(u->e10) > UNIT_MAX_E10 || abs(u->dim_len) > UNIT_MAX_DIM || abs(u->dim_time) > UNIT_MAX_DIM ||
        abs(u->dim_angle) > UNIT_MAX_DIM) {
        fail(p, "exponent out of range in '%.40s'", p->s);
        return -1;
    }
    return 0;
}

static int parse_primary(uparser *p, io_wcon_unit *u) {
    skip_ws(p);
    const char *s = p->s + p->pos;
    if (*s == '(') {
        if (p->depth >= UNIT_MAX_DEPTH) {
            fail(p, "parentheses nested too deeply in '%.40s'", p->s);
            return -1;
        }
        p->pos++;
        p->depth++;
        int rc = parse_expr(p, u);
        p->depth--;
        if (rc) return -1;
        skip_ws(p);
        if (p->s[p->pos] != ')') {
            fail(p, "missing ')' in '%s'", p->s);
            return -1;
        }
        p->pos++;
        return 0;
    }
    if (isdigit((unsigned char)*s) || *s == '.') return parse_number(p, u);
    if (is_word_start(s)) {
        size_t i = 0;
        int k;
        while ((k = is_word_start(s + i)) != 0) i += (size_t)k;
        p->pos += i;
        return resolve_word(p, s, i, u);
    }
    if (*s == 0) fail(p, "'%s' ends where a unit is expected", p->s);
    else fail(p, "unexpected character in '%s'", p->s);
    return -1;
}

static int parse_power(uparser *p, io_wcon_unit *u) {
    if (parse_primary(p, u)) return -1;
    size_t save = p->pos;
    skip_ws(p);
    if (p->s[p->pos] != '^') {
        p->pos = save;
        return 0;
    }
    p->pos++;
    skip_ws(p);
    int sign = 1;
    if (p->s[p->pos] == '-' || p->s[p->pos] == '+') sign = p->s[p->pos++] == '-' ? -1 : 1;
    if (!isdigit((unsigned char)p->s[p->pos])) {
        fail(p, "'^' needs an integer power in '%s'", p->s);
        return -1;
    }
    int n = 0;
    while (isdigit((unsigned char)p->s[p->pos])) {
        n = n * 10 + (p->s[p->pos++] - '0');
        if (n > 64) {
            fail(p, "power too large in '%s'", p->s);
            return -1;
        }
    }
    *u = upow(*u, sign * n);
    return check_range(p, u);
}

static int parse_product(uparser *p, io_wcon_unit *u) {
    if (parse_power(p, u)) return -1;
    for (;;) {
        size_t save = p->pos;
        int ws = skip_ws(p);
        const char *s = p->s + p->pos;
        io_wcon_unit v;
        if (*s == '*') {
            p->pos++;
            if (parse_power(p, &v)) return -1;
            *u = umul(*u, v);
            if (check_range(p, u)) return -1;
        } else if (ws && (*s == '(' || isdigit((unsigned char)*s) || *s == '.' || is_word_start(s))) {
            if (parse_power(p, &v)) return -1;
            *u = umul(*u, v);
            if (check_range(p, u)) return -1;
        } else {
            p->pos = save;
            return 0;
        }
    }
}

static int parse_expr(uparser *p, io_wcon_unit *u) {
    if (parse_product(p, u)) return -1;
    for (;;) {
        size_t save = p->pos;
        skip_ws(p);
        if (p->s[p->pos] != '/') {
            p->pos = save;
            return 0;
        }
        p->pos++;
        io_wcon_unit v;
        if (parse_product(p, &v)) return -1;
        *u = udiv(*u, v);
        if (check_range(p, u)) return -1;
    }
}

int io_wcon_unit_parse(const char *s, io_wcon_unit *u, char *why, size_t whylen) {
    uparser p = {s ? s : "", 0, why, whylen, 0, 0};
    if (why && whylen) why[0] = 0;
    *u = unit_one();
    /* Temperatures: the whole string, surrounding whitespace allowed. */
    size_t a = 0, b = strlen(p.s);
    while (a < b && isspace((unsigned char)p.s[a])) a++;
    while (b > a && isspace((unsigned char)p.s[b - 1])) b--;
    static const struct {
        const char *name;
        io_wcon_temp t;
    } temps[] = {
        {"C", IO_WCON_TEMP_C},          {"celsius", IO_WCON_TEMP_C},    {"Celsius", IO_WCON_TEMP_C},
        {"centigrade", IO_WCON_TEMP_C}, {"Centigrade", IO_WCON_TEMP_C}, {"F", IO_WCON_TEMP_F},
        {"fahrenheit", IO_WCON_TEMP_F}, {"Fahrenheit", IO_WCON_TEMP_F}, {"K", IO_WCON_TEMP_K},
        {"kelvin", IO_WCON_TEMP_K},     {"Kelvin", IO_WCON_TEMP_K},
    };
    for (size_t i = 0; i < NELEM(temps); i++) {
        if (strlen(temps[i].name) == b - a && memcmp(temps[i].name, p.s + a, b - a) == 0) {
            u->temp = temps[i].t;
            return 0;
        }
    }
    skip_ws(&p);
    if (p.s[p.pos] == 0) return 0; /* "" is dimensionless 1 */
    io_wcon_unit r;
    if (parse_expr(&p, &r)) return -1;
    skip_ws(&p);
    if (p.s[p.pos] != 0) {
        fail(&p, "unexpected text after the unit in '%s'", p.s);
        return -1;
    }
    if (!(r.mant > 0) || !isfinite(r.mant)) { /* e.g. a huge factor raised to a power */
        fail(&p, "factor out of range in '%.40s'", p.s);
        return -1;
    }
    *u = r;
    return 0;
}

/* 10^e, exact for |e| <= 22. */
static double pow10i(int e) {
    static const double t[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                               1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                               1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
    if (e >= 0 && e <= 22) return t[e];
    return pow(10.0, e);
}

double io_wcon_unit_factor(const io_wcon_unit *u, int target_e10) {
    int e = u->e10 - target_e10;
    if (e >= 0) return u->mant * pow10i(e);
    if (e >= -22) return u->mant / pow10i(-e);
    return u->mant * pow(10.0, e);
}

double io_wcon_unit_to_canonical(const io_wcon_unit *u, double v) {
    switch (u->temp) {
    case IO_WCON_TEMP_C: return v;
    case IO_WCON_TEMP_F: return (v - 32.0) * 5.0 / 9.0;
    case IO_WCON_TEMP_K: return v - 273.15;
    default: return v * io_wcon_unit_factor(u, 0);
    }
}

int io_wcon_unit_kind(const io_wcon_unit *u) {
    if (u->temp != IO_WCON_TEMP_NONE || u->dim_angle != 0) return 0;
    if (u->dim_len == 1 && u->dim_time == 0) return 1;
    if (u->dim_len == 0 && u->dim_time == 1) return 2;
    return 0;
}
