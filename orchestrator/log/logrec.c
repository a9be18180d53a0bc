/* The MCAP message records of a batch of signal messages, built in C (orchestrator/log/logrec.py).
 *
 * Plain C99 with 64-bit integers, no Python C API: loaded with ctypes, so every call runs without the GIL.
 * The bytes are those of orchestrator/log/signal_batch.py (the Python reference path) byte for byte:
 * a 31-byte message record header (opcode 0x05, record length, channel id, sequence, log time, publish
 * time; little-endian), then {"t":<time>,"name":<value>,...} with each float64 in its shortest round-trip
 * form, laid out as orjson writes it (digits as Python's repr; fixed notation for decimal exponents -5..15,
 * else d.ddde+X / d.ddde-X; 1.0 for integers) and 1e999 / -1e999 / null for +inf / -inf / NaN.
 *
 * The shortest digits: the Schubfach algorithm (R. Giulietti, "The Schubfach way to render doubles", 2020):
 * with k = floor(log10 2^q) the rounding interval of c 2^q spans less than 10 units of 10^k, so the shortest
 * decimal in it is the one multiple of 10 it holds, else the nearer of floor(v) and floor(v) + 1 (ties to
 * even); v and the bounds are computed with round-to-odd from a 126-bit table of 10^-k (logrec_pow10.h).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "logrec_pow10.h"

#define MASK63 0x7fffffffffffffffULL
#define C_MIN (1ULL << 52)
#define Q_MIN (-1074)
#define NUMBER_MAX 25          /* the longest number text: -1.2345678901234567e-308 is 24 bytes */

static inline uint64_t mul_high(uint64_t a, uint64_t b)
{
#if defined(__SIZEOF_INT128__) && !defined(DCW_NO_INT128)    /* DCW_NO_INT128: the portable path */
    return (uint64_t)(((unsigned __int128)a * b) >> 64);
#else
    uint64_t a0 = a & 0xffffffffu, a1 = a >> 32, b0 = b & 0xffffffffu, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
    return p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
#endif
}

/* floor(log10 2^e), floor(log10 (3/4) 2^e), floor(log2 10^e) (exact over the float64 range) */
static inline int floor_log10_pow2(int e) { return (int)(((int64_t)e * 661971961083LL) >> 41); }
static inline int floor_log10_three_quarters_pow2(int e)
{
    return (int)(((int64_t)e * 661971961083LL - 274743187321LL) >> 41);
}
static inline int floor_log2_pow10(int e) { return (int)(((int64_t)e * 913124641741LL) >> 38); }

/* floor(g cp / 2^127), with its lowest bit set when the product has a fraction (round to odd) */
static inline uint64_t round_odd(uint64_t g1, uint64_t g0, uint64_t cp)
{
    uint64_t x1 = mul_high(g0, cp);
    uint64_t y0 = g1 * cp;
    uint64_t y1 = mul_high(g1, cp);
    uint64_t z = (y0 >> 1) + x1;
    uint64_t vbp = y1 + (z >> 63);
    return vbp | (((z & MASK63) + MASK63) >> 63);
}

/* The shortest decimal f 10^e (f may end in zeros) that rounds to the positive finite float64 of ``bits``. */
static void shortest(uint64_t bits, uint64_t *f_out, int *e_out)
{
    uint64_t t = bits & (C_MIN - 1), c;
    int bq = (int)((bits >> 52) & 0x7ff), q;
    if (bq != 0) {
        int mq = 1075 - bq;
        c = C_MIN | t;
        if (mq > 0 && mq < 53) {               /* an integer below 2^53 is its own shortest form */
            uint64_t f = c >> mq;
            if ((f << mq) == c) {
                *f_out = f;
                *e_out = 0;
                return;
            }
        }
        q = -mq;
    } else {
        c = t;
        q = Q_MIN;
    }
    uint64_t out = c & 1, cb = c << 2, cbr = cb + 2, cbl;
    int k;
    if (c != C_MIN || q == Q_MIN) {
        cbl = cb - 2;
        k = floor_log10_pow2(q);
    } else {                                    /* the gap below is half the gap above */
        cbl = cb - 1;
        k = floor_log10_three_quarters_pow2(q);
    }
    int h = q + floor_log2_pow10(-k) + 2;
    uint64_t g1 = DCW_G[k - DCW_K_MIN][0], g0 = DCW_G[k - DCW_K_MIN][1];
    uint64_t vb = round_odd(g1, g0, cb << h), vbl = round_odd(g1, g0, cbl << h),
             vbr = round_odd(g1, g0, cbr << h);
    uint64_t s = vb >> 2;
    if (s >= 10) {
        uint64_t sp10 = s / 10 * 10, tp10 = sp10 + 10;
        int upin = vbl + out <= sp10 << 2, wpin = (tp10 << 2) + out <= vbr;
        if (upin != wpin) {
            *f_out = upin ? sp10 : tp10;
            *e_out = k;
            return;
        }
    }
    uint64_t s1 = s + 1;
    int uin = vbl + out <= s << 2, win = (s1 << 2) + out <= vbr;
    *e_out = k;
    if (uin != win) {
        *f_out = uin ? s : s1;
        return;
    }
    int64_t cmp = (int64_t)(vb - ((s + s1) << 1));
    *f_out = (cmp < 0 || (cmp == 0 && (s & 1) == 0)) ? s : s1;
}

static const char PAIRS[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* The text of x (forms as in the file comment); returns its length (at most NUMBER_MAX - 1). */
static int number_text(double x, char *p)
{
    uint64_t bits;
    memcpy(&bits, &x, 8);
    char *start = p;
    if (isnan(x)) {
        memcpy(p, "null", 4);
        return 4;
    }
    if (bits >> 63) {
        *p++ = '-';
        bits &= MASK63;
    }
    if (bits == 0x7ff0000000000000ULL) {
        memcpy(p, "1e999", 5);
        return (int)(p - start) + 5;
    }
    if (bits == 0) {
        memcpy(p, "0.0", 3);
        return (int)(p - start) + 3;
    }
    uint64_t f;
    int e;
    shortest(bits, &f, &e);
    while (f % 10 == 0) {
        f /= 10;
        e++;
    }
    char d[20];
    char *q = d + 20;
    uint64_t r = f;
    while (r >= 100) {                          /* two digits a division */
        uint64_t two = r % 100;
        r /= 100;
        q -= 2;
        memcpy(q, PAIRS + 2 * two, 2);
    }
    if (r >= 10) {
        q -= 2;
        memcpy(q, PAIRS + 2 * r, 2);
    } else {
        *--q = (char)('0' + r);
    }
    const char *digits = q;
    int n = (int)(d + 20 - q);
    int E = e + n - 1;                          /* x = d.ddd 10^E */
    if (E >= 16 || E < -5) {
        *p++ = digits[0];
        if (n > 1) {
            *p++ = '.';
            memcpy(p, digits + 1, n - 1);
            p += n - 1;
        }
        *p++ = 'e';
        *p++ = E < 0 ? '-' : '+';
        int a = E < 0 ? -E : E;
        if (a >= 100)
            *p++ = (char)('0' + a / 100);
        if (a >= 10)
            *p++ = (char)('0' + a / 10 % 10);
        *p++ = (char)('0' + a % 10);
    } else if (E < 0) {
        memcpy(p, "0.00000", 1 - E);            /* "0." and -E - 1 zeros */
        p += 1 - E;
        memcpy(p, digits, n);
        p += n;
    } else if (n <= E + 1) {
        memcpy(p, digits, n);
        p += n;
        memset(p, '0', E + 1 - n);
        p += E + 1 - n;
        memcpy(p, ".0", 2);
        p += 2;
    } else {
        memcpy(p, digits, E + 1);
        p += E + 1;
        *p++ = '.';
        memcpy(p, digits + E + 1, n - E - 1);
        p += n - E - 1;
    }
    return (int)(p - start);
}

/* Each value's text into out (NUMBER_MAX bytes a value at most); lengths[i]; returns the bytes written. */
int64_t dcw_log_numbers(int64_t n, const double *values, char *out, int64_t *lengths)
{
    char *p = out;
    for (int64_t i = 0; i < n; i++) {
        int len = number_text(values[i], p);
        lengths[i] = len;
        p += len;
    }
    return (int64_t)(p - out);
}

static inline void put_le(char *p, uint64_t v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        p[i] = (char)(v >> (8 * i) & 0xff);
}

/* log time [ns] as numpy's rint(t * 1e9).astype(int64) (round half to even; INT64_MIN if not finite) */
static inline int64_t time_ns(double t)
{
    double x = t * 1e9;
    if (!(x > -9.2e18 && x < 9.2e18))
        return INT64_MIN;
    return (int64_t)nearbyint(x);
}

/* The last time rendered (the messages of a step share it): its bits, text and log time [ns]. */
typedef struct {
    uint64_t bits;
    int valid, len;
    int64_t ns;
    char text[NUMBER_MAX];
} time_cache;

/* One message record at p: channel id, m values at v with their keys ka[0..m] into keys, time t [s],
 * sequence number seq; its log time [ns] into *ns. Returns the end of the record. */
static char *write_message(char *p, int channel, int m, const int64_t *ka, const char *keys, double t,
                           const double *v, uint64_t seq, int64_t *ns, time_cache *tc)
{
    char *rec = p;
    uint64_t tbits;
    memcpy(&tbits, &t, 8);
    if (!tc->valid || tc->bits != tbits) {
        tc->valid = 1;
        tc->bits = tbits;
        tc->len = number_text(t, tc->text);
        tc->ns = time_ns(t);
    }
    p += 31;
    memcpy(p, "{\"t\":", 5);
    p += 5;
    memcpy(p, tc->text, (size_t)tc->len);
    p += tc->len;
    for (int c = 0; c < m; c++) {
        int64_t len = ka[c + 1] - ka[c];
        memcpy(p, keys + ka[c], (size_t)len);
        p += len;
        p += number_text(v[c], p);
    }
    *p++ = '}';
    int64_t data = (int64_t)(p - rec) - 31;
    *ns = tc->ns;
    rec[0] = 0x05;
    put_le(rec + 1, (uint64_t)(data + 22), 8);
    put_le(rec + 9, (uint64_t)channel, 2);
    put_le(rec + 11, seq, 4);
    put_le(rec + 15, (uint64_t)*ns, 8);
    put_le(rec + 23, (uint64_t)*ns, 8);
    return p;
}

/* The most bytes the record of a message of m values with key_bytes of keys takes. */
static inline int64_t record_bound(int m, int64_t key_bytes) { return 31 + 6 + NUMBER_MAX * (m + 1) + key_bytes; }

/* The records of n signal messages in file order: message i is on topic topic[i] at time t[i] [s], its
 * values at values + value_at[i]. Topic j: channel id channel[j], nvals[j] values, their keys (,"name":)
 * key_at[key0[j] + v] .. key_at[key0[j] + v + 1] in keys. Sequence numbers from first_sequence. Writes at
 * most cap bytes to out; per message its channel id, log time [ns] and record bytes. Returns the bytes
 * written, or -1 - i when message i does not fit (the caller's bound was wrong). */
int64_t dcw_log_records(int64_t n, const int32_t *topic, const double *t, const int64_t *value_at,
                        const double *values, const int32_t *channel, const int32_t *nvals,
                        const int64_t *key0, const int64_t *key_at, const char *keys,
                        int64_t first_sequence, char *out, int64_t cap,
                        int64_t *channels_out, int64_t *times_ns_out, int64_t *lengths_out)
{
    char *p = out, *end = out + cap;
    time_cache tc = {0};
    for (int64_t i = 0; i < n; i++) {
        int j = topic[i], m = nvals[j];
        const int64_t *ka = key_at + key0[j];
        if (end - p < record_bound(m, ka[m] - ka[0]))
            return -1 - i;
        char *q = write_message(p, channel[j], m, ka, keys, t[i], values + value_at[i],
                                (uint64_t)(first_sequence + i), times_ns_out + i, &tc);
        channels_out[i] = channel[j];
        lengths_out[i] = q - p;
        p = q;
    }
    return (int64_t)(p - out);
}

/* The records of a batch of row topics (orchestrator/log/signal_buffer.py, ``set_rows``): ``rows`` steps at
 * times t [s], each a row of ``width`` values at v; step by step, and in a step topic by topic (n_topics
 * topics: topic c on tids[c], its values at offset at[c] of the row), the order the Python path gives them.
 * Topics described, output and return value as for dcw_log_records. */
int64_t dcw_rows_build(int64_t rows, int64_t width, const double *t, const double *v, int32_t n_topics,
                       const int32_t *tids, const int64_t *at, const int32_t *channel, const int32_t *nvals,
                       const int64_t *key0, const int64_t *key_at, const char *keys, int64_t first_sequence,
                       char *out, int64_t cap, int64_t *channels_out, int64_t *times_ns_out, int64_t *lengths_out)
{
    char *p = out, *end = out + cap;
    int64_t i = 0;
    time_cache tc = {0};
    for (int64_t r = 0; r < rows; r++) {
        for (int32_t c = 0; c < n_topics; c++, i++) {
            int j = tids[c], m = nvals[j];
            const int64_t *ka = key_at + key0[j];
            if (end - p < record_bound(m, ka[m] - ka[0]))
                return -1 - i;
            char *q = write_message(p, channel[j], m, ka, keys, t[r], v + r * width + at[c],
                                    (uint64_t)(first_sequence + i), times_ns_out + i, &tc);
            channels_out[i] = channel[j];
            lengths_out[i] = q - p;
            p = q;
        }
    }
    return (int64_t)(p - out);
}

/* The message index records of one chunk (MCAP opcode 0x07: record length, channel id, then the (log
 * time, offset) pairs of the channel's messages in file order), one per channel with messages, by
 * increasing channel id. Messages i < n in file order: channel ch[i] (0 <= ch[i] < n_channels), log time
 * lt[i], offset off[i] in the chunk. count: n_channels int64 of scratch. where[c]: the record's offset in
 * out (-1: no messages). out: at least 16 n + 15 n_channels bytes. Returns the bytes written. */
int64_t dcw_log_message_indexes(int64_t n, const int64_t *ch, const int64_t *lt, const int64_t *off,
                                int64_t n_channels, int64_t *count, int64_t *where, char *out)
{
    memset(count, 0, sizeof(int64_t) * (size_t)n_channels);
    for (int64_t i = 0; i < n; i++)
        count[ch[i]]++;
    int64_t at = 0;
    for (int64_t c = 0; c < n_channels; c++) {
        if (count[c] == 0) {
            where[c] = -1;
            continue;
        }
        char *rec = out + at;
        rec[0] = 0x07;
        put_le(rec + 1, (uint64_t)(6 + 16 * count[c]), 8);
        put_le(rec + 9, (uint64_t)c, 2);
        put_le(rec + 11, (uint64_t)(16 * count[c]), 4);
        where[c] = at;
        at += 15 + 16 * count[c];
        count[c] = where[c] + 15;              /* from here: where the channel's next pair goes */
    }
    for (int64_t i = 0; i < n; i++) {
        char *pair = out + count[ch[i]];
        put_le(pair, (uint64_t)lt[i], 8);
        put_le(pair + 8, (uint64_t)off[i], 8);
        count[ch[i]] += 16;
    }
    return at;
}
