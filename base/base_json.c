/* base_json.c — the one JSON writer (see base.h): compact output through a byte callback, one
 * string escaping and one number format, usage and write errors remembered until wc_json_end.
 * wc_json_embed re-emits an existing JSON text through yajl's parser (the yajl "reformat" idiom). */
#include "base/base.h"

#include <stdio.h>
#include <string.h>
#include <yajl/yajl_parse.h>

void wc_json_begin(wc_json *j, wc_write_fn fn, void *ctx) {
    memset(j, 0, sizeof *j);
    j->fn = fn;
    j->ctx = ctx;
}

static void flush(wc_json *j) {
    if (j->n && j->status != WC_EWRITE && j->fn(j->ctx, j->buf, j->n) != 0) j->status = WC_EWRITE;
    j->n = 0;
}

static void put(wc_json *j, const char *s, size_t n) {
    if (j->n + n > sizeof j->buf) {
        flush(j);
        if (n > sizeof j->buf) {
            if (j->status != WC_EWRITE && j->fn(j->ctx, s, n) != 0) j->status = WC_EWRITE;
            return;
        }
    }
    memcpy(j->buf + j->n, s, n);
    j->n += n;
}

static void misuse(wc_json *j) {
    if (j->status == WC_OK) j->status = WC_EARG;
}

/* Before a value: the comma, or nothing after a key; a value where a key belongs is misuse. */
static void before_value(wc_json *j) {
    if (j->depth == 0) {
        j->top++;
        return;
    }
    int d = j->depth - 1;
    if (j->open[d] == '{') {
        if (!j->after_key) misuse(j);
        j->after_key = 0;
        return;
    }
    if (j->items[d]) put(j, ",", 1);
    j->items[d] = 1;
}

static void escaped(wc_json *j, const char *s, size_t n) {
    static const char hex[] = "0123456789ABCDEF";
    put(j, "\"", 1);
    size_t run = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        const char *e = NULL;
        char u[7];
        switch (c) {
        case '"': e = "\\\""; break;
        case '\\': e = "\\\\"; break;
        case '\b': e = "\\b"; break;
        case '\f': e = "\\f"; break;
        case '\n': e = "\\n"; break;
        case '\r': e = "\\r"; break;
        case '\t': e = "\\t"; break;
        default:
            if (c < 0x20) {
                memcpy(u, "\\u00", 4);
                u[4] = hex[c >> 4];
                u[5] = hex[c & 15];
                u[6] = 0;
                e = u;
            }
        }
        if (!e) continue;
        put(j, s + run, i - run);
        put(j, e, strlen(e));
        run = i + 1;
    }
    put(j, s + run, n - run);
    put(j, "\"", 1);
}

static void open_level(wc_json *j, char c) {
    before_value(j);
    if (j->depth >= WC_JSON_DEPTH) {
        misuse(j);
        return;
    }
    j->open[j->depth] = (unsigned char)c;
    j->items[j->depth] = 0;
    j->depth++;
    put(j, &c, 1);
}

static void close_level(wc_json *j, char open, char close) {
    if (j->depth == 0 || j->open[j->depth - 1] != (unsigned char)open || j->after_key) {
        misuse(j);
        return;
    }
    j->depth--;
    put(j, &close, 1);
}

void wc_json_obj(wc_json *j) { open_level(j, '{'); }
void wc_json_obj_end(wc_json *j) { close_level(j, '{', '}'); }
void wc_json_arr(wc_json *j) { open_level(j, '['); }
void wc_json_arr_end(wc_json *j) { close_level(j, '[', ']'); }

void wc_json_key(wc_json *j, const char *key) {
    int d = j->depth - 1;
    if (d < 0 || j->open[d] != '{' || j->after_key) {
        misuse(j);
        return;
    }
    if (j->items[d]) put(j, ",", 1);
    j->items[d] = 1;
    escaped(j, key, strlen(key));
    put(j, ":", 1);
    j->after_key = 1;
}

void wc_json_strn(wc_json *j, const char *s, size_t n) {
    before_value(j);
    escaped(j, s, n);
}

void wc_json_str(wc_json *j, const char *s) {
    if (!s) wc_json_null(j);
    else wc_json_strn(j, s, strlen(s));
}

void wc_json_null(wc_json *j) {
    before_value(j);
    put(j, "null", 4);
}

void wc_json_bool(wc_json *j, int v) {
    before_value(j);
    if (v) put(j, "true", 4);
    else put(j, "false", 5);
}

void wc_json_int(wc_json *j, long long v) {
    char b[32];
    int k = snprintf(b, sizeof b, "%lld", v);
    before_value(j);
    put(j, b, (size_t)k);
}

void wc_json_num(wc_json *j, double v) {
    char b[WC_NUM_MAX];
    if (v != v || v - v != 0) { /* NaN, +-Inf */
        wc_json_null(j);
        return;
    }
    int k = wc_fmt_num(b, v);
    before_value(j);
    put(j, b, (size_t)k);
}

void wc_json_number_text(wc_json *j, const char *text, size_t n) {
    before_value(j);
    put(j, text, n);
}

void wc_json_kstr(wc_json *j, const char *key, const char *s) {
    wc_json_key(j, key);
    wc_json_str(j, s);
}
void wc_json_knum(wc_json *j, const char *key, double v) {
    wc_json_key(j, key);
    wc_json_num(j, v);
}
void wc_json_kint(wc_json *j, const char *key, long long v) {
    wc_json_key(j, key);
    wc_json_int(j, v);
}
void wc_json_kbool(wc_json *j, const char *key, int v) {
    wc_json_key(j, key);
    wc_json_bool(j, v);
}

void wc_json_raw(wc_json *j, const char *s, size_t n) {
    if (j->depth) misuse(j);
    put(j, s, n);
}

int wc_json_end(wc_json *j) {
    flush(j);
    if (j->depth || j->after_key) misuse(j);
    return j->status;
}

/* ---- embedding a JSON text --------------------------------------------------------------- */

static int fw_null(void *c) {
    wc_json_null(c);
    return 1;
}
static int fw_bool(void *c, int b) {
    wc_json_bool(c, b);
    return 1;
}
static int fw_number(void *c, const char *s, size_t n) {
    wc_json_number_text(c, s, n);
    return 1;
}
static int fw_string(void *c, const unsigned char *s, size_t n) {
    wc_json_strn(c, (const char *)s, n);
    return 1;
}
static int fw_key(void *c, const unsigned char *s, size_t n) {
    char small[256];
    wc_json *j = c;
    if (n < sizeof small) { /* keys are short; a long one is copied for the NUL */
        memcpy(small, s, n);
        small[n] = 0;
        wc_json_key(j, small);
        return 1;
    }
    wc_buf b = {0};
    wc_buf_put(&b, s, n);
    if (b.oom) return 0;
    wc_json_key(j, b.s);
    wc_buf_free(&b);
    return 1;
}
static int fw_map_open(void *c) {
    wc_json_obj(c);
    return 1;
}
static int fw_map_close(void *c) {
    wc_json_obj_end(c);
    return 1;
}
static int fw_arr_open(void *c) {
    wc_json_arr(c);
    return 1;
}
static int fw_arr_close(void *c) {
    wc_json_arr_end(c);
    return 1;
}

static const yajl_callbacks k_forward = {fw_null,   fw_bool,     NULL,         NULL,        fw_number, fw_string,
                                         fw_map_open, fw_key,    fw_map_close, fw_arr_open, fw_arr_close};

static int parses(const char *json, const yajl_callbacks *cb, void *ctx) {
    yajl_handle h = yajl_alloc(cb, NULL, ctx);
    if (!h) return 0;
    int ok = yajl_parse(h, (const unsigned char *)json, strlen(json)) == yajl_status_ok &&
             yajl_complete_parse(h) == yajl_status_ok;
    yajl_free(h);
    return ok;
}

int wc_json_embed(wc_json *j, const char *json) {
    if (!json || !parses(json, NULL, NULL)) { /* check first: never half a value */
        wc_json_null(j);
        return json ? WC_EFORMAT : WC_OK;
    }
    return parses(json, &k_forward, j) ? WC_OK : WC_ENOMEM;
}

/* ---- documents in memory -------------------------------------------------------------------- */

wc_json *wc_json_doc_open(wc_json_doc *d) {
    memset(d, 0, sizeof *d);
    wc_json_begin(&d->j, wc_buf_write, &d->b);
    return &d->j;
}

char *wc_json_doc_take(wc_json_doc *d) {
    char *s = wc_json_end(&d->j) == WC_OK ? wc_buf_take(&d->b) : NULL;
    wc_buf_free(&d->b);
    return s;
}
