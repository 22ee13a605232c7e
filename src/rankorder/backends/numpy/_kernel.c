/* The reference's step loop in C: the same double operations, in the same order, as
 * numpy_loop.py's NumPy loop (docs/semantics.md). Built with -ffp-contract=off (no fused
 * multiply-add) and without -ffast-math, so every product and sum is rounded as in NumPy.
 *
 * Called once per run (or once per step when weights are recorded); returns the first
 * step it did not do (== k_end when done, less when the spike buffer would overflow).
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef int64_t i64;
typedef int32_t i32;
typedef uint8_t u8;

/* a spike recorded: (source, trial, step, neuron) as 32-bit integers (c_loop.py checks that they fit), and
 * one more for its (source, trial) in counts */
#define RECORD(src, b, k, j) do { i32 *o_ = out + 4 * (*n_out); o_[0] = (i32)(src); o_[1] = (i32)(b); \
    o_[2] = (i32)(k); o_[3] = (i32)(j); (*n_out)++; counts[(src) * trials + (b)]++; } while (0)

static inline double clip(double w, double lo, double hi) {
    w = w < lo ? lo : w; /* np.maximum(w, lo) */
    return w > hi ? hi : w; /* np.minimum(w, hi) */
}

/* Each entry point's prototype is written once, here: the definition below uses it, and the library exports
 * it as a string (<name>_signature), which kernel_signature.py checks against its ctypes declaration at load. */
#define TEXT(...) #__VA_ARGS__
#define AS_TEXT(...) TEXT(__VA_ARGS__)

#define RO_RUN_PROTOTYPE \
    i64 ro_run(i64 k_start, i64 k_end, i64 trials, i64 steps, \
               /* populations */ \
               i64 n_pops, const i64 *size, const i64 *depth, const i64 *refractory, const i64 *reset_interval, \
               const i64 *reset_offset, const double *keep_u, const double *keep_v, const double *vth, \
               double **bias, const u8 *bias_shared, double **u, double **v, i64 **ref_end, double **ring, \
               u8 **pending, u8 *stable, u8 *rest, \
               /* sources: inputs first (raster per input), then populations; current spikes per source */ \
               i64 n_inputs, const i64 *in_size, u8 **raster, u8 **spk, u8 *fired, \
               /* projections */ \
               i64 n_proj, const i64 *pre, const i64 *post, const i64 *delay, const i64 *kind, double **W, \
               i64 **indptr, i64 **indices, double **data, double *tmp, \
               /* plasticity: per projection (ignored unless learn[p]) */ \
               const u8 *learn, const double *A_plus, const double *A_minus, const double *dx, const double *dy, \
               const double *w_min, const double *w_max, const u8 *full, u8 **mask, double **x, double **y, \
               u8 *x_live, u8 *y_live, u8 *clean, \
               /* spikes out: (source, trial, step, neuron) in step order, sources numbered populations first, \
                * then inputs; counts per (source, trial) */ \
               i32 *out, i64 *n_out, i64 cap, i64 *counts)

const char ro_run_signature[] = AS_TEXT(RO_RUN_PROTOTYPE);

RO_RUN_PROTOTYPE
{
    i64 total_neurons = 0, max_size = 1;
    for (i64 p = 0; p < n_pops; p++) {
        total_neurons += size[p] * trials;
        if (size[p] > max_size) max_size = size[p];
    }
    for (i64 s = 0; s < n_inputs; s++) total_neurons += in_size[s] * trials; /* inputs are recorded too */
    i64 *cols = malloc((size_t)max_size * sizeof(i64)); /* the post neurons that spiked, ascending */
    if (!cols) return -1;
    if (k_start == 0) { /* a run's first call sets its state: the buffers may hold an earlier run's */
        for (i64 p = 0; p < n_pops; p++) {
            i64 n = size[p] * trials;
            memset(u[p], 0, (size_t)n * sizeof(double));
            memset(v[p], 0, (size_t)n * sizeof(double));
            memset(ring[p], 0, (size_t)(depth[p] * n) * sizeof(double));
            memset(spk[n_inputs + p], 0, (size_t)n);
            for (i64 i = 0; refractory[p] && i < n; i++) ref_end[p][i] = -1;
        }
        for (i64 s = 0; s < n_inputs; s++) memset(spk[s], 0, (size_t)(in_size[s] * trials));
    }
    for (i64 k = k_start; k < k_end; k++) {
        if (cap - *n_out < total_neurons) { free(cols); return k; }
        /* 1. inputs */
        for (i64 s = 0; s < n_inputs; s++) {
            i64 n = in_size[s];
            u8 any = 0;
            for (i64 b = 0; b < trials; b++) {
                const u8 *src = raster[s] + (b * steps + k) * n;
                memcpy(spk[s] + b * n, src, (size_t)n);
                for (i64 i = 0; i < n; i++) {
                    if (!src[i]) continue;
                    any = 1;
                    RECORD(n_pops + s, b, k, i);
                }
            }
            fired[s] = any;
        }
        /* 2. populations */
        for (i64 p = 0; p < n_pops; p++) {
            i64 n = size[p] * trials, src = n_inputs + p;
            i64 slot = k % depth[p];
            u8 has_in = pending[p][slot];
            u8 reset = reset_interval[p] && k % reset_interval[p] == reset_offset[p];
            u8 *sp = spk[src];
            if (fired[src]) memset(sp, 0, (size_t)n);
            fired[src] = 0;
            if (stable[p] && !has_in && !reset) continue;
            /* at rest: the state is what a reset followed by an input-free step gives, so such a step changes nothing */
            if (rest[p] && reset && !has_in) continue;
            double *uu = u[p], *vv = v[p], *a = ring[p] + slot * n;
            i64 *re = ref_end[p];
            double ku = keep_u[p], kv = keep_v[p], th = vth[p];
            i64 refr = refractory[p], m = size[p];
            if (reset) { memset(uu, 0, (size_t)n * sizeof(double)); memset(vv, 0, (size_t)n * sizeof(double)); }
            u8 any = 0, moved = 0;
            i64 busy = 0; /* a neuron refractory now or later */
            for (i64 b = 0; b < trials && !refr; b++) {
                /* no refractoriness: branch-free, so the compiler vectorises it; spikes are recorded after */
                const double *bb = bias[p] + (bias_shared[p] ? 0 : b * m), *ab = a + b * m;
                double *ub = uu + b * m, *vb = vv + b * m;
                u8 *sb = sp + b * m, an = 0, mv = 0;
                if (has_in) {
                    for (i64 j = 0; j < m; j++) {
                        double un = ub[j] * ku + ab[j];
                        double vn = vb[j] * kv + un;
                        vn = vn + bb[j];
                        u8 sj = vn > th;
                        mv |= (un != ub[j]) | (vn != vb[j]);
                        an |= sj;
                        sb[j] = sj;
                        ub[j] = un;
                        vb[j] = sj ? 0.0 : vn;
                    }
                } else {
                    for (i64 j = 0; j < m; j++) {
                        double un = ub[j] * ku;
                        double vn = vb[j] * kv + un;
                        vn = vn + bb[j];
                        u8 sj = vn > th;
                        mv |= (un != ub[j]) | (vn != vb[j]);
                        an |= sj;
                        sb[j] = sj;
                        ub[j] = un;
                        vb[j] = sj ? 0.0 : vn;
                    }
                }
                moved |= mv;
                if (an) {
                    any = 1;
                    for (i64 j = 0; j < m; j++) {
                        if (!sb[j]) continue;
                        RECORD(p, b, k, j);
                    }
                }
            }
            for (i64 b = 0; b < trials && refr; b++) {
                const double *bb = bias[p] + (bias_shared[p] ? 0 : b * m);
                for (i64 j = 0; j < m; j++) {
                    i64 i = b * m + j;
                    double un = has_in ? uu[i] * ku + a[i] : uu[i] * ku;
                    double vn;
                    if (refr && !(re[i] < k)) vn = vv[i];
                    else { vn = vv[i] * kv + un; vn = vn + bb[j]; }
                    if (vn > th) {
                        vn = 0.0;
                        sp[i] = 1;
                        any = 1;
                        if (refr) re[i] = k + refr;
                        RECORD(p, b, k, j);
                    }
                    if (refr && re[i] >= k) busy = 1;
                    if (un != uu[i] || vn != vv[i]) moved = 1;
                    uu[i] = un;
                    vv[i] = vn;
                }
            }
            if (has_in) { memset(a, 0, (size_t)n * sizeof(double)); pending[p][slot] = 0; }
            stable[p] = !(any || has_in || reset || busy || moved);
            if (reset && !has_in && !any) rest[p] = 1;
            else if (has_in || any || moved) rest[p] = 0;
            fired[src] = any;
        }
        /* 3. projections: the sum over spiking rows (in row order), then into the ring */
        for (i64 q = 0; q < n_proj; q++) {
            i64 s = pre[q];
            if (!fired[s]) continue;
            i64 tp = post[q], n_post = size[tp];
            i64 n_pre = s < n_inputs ? in_size[s] : size[s - n_inputs];
            i64 slot = (k + delay[q]) % depth[tp];
            double *r = ring[tp] + slot * n_post * trials;
            const u8 *sp = spk[s];
            pending[tp][slot] = 1;
            if (kind[q] == 0) { /* one_to_one */
                const double *w = W[q];
                for (i64 b = 0; b < trials; b++)
                    for (i64 i = 0; i < n_pre; i++)
                        if (sp[b * n_pre + i]) r[b * n_post + i] += w[i * n_post + i];
                continue;
            }
            for (i64 b = 0; b < trials; b++) {
                const u8 *sb = sp + b * n_pre;
                double *rb = r + b * n_post;
                i64 first = -1, count = 0;
                for (i64 i = 0; i < n_pre; i++) if (sb[i]) { if (first < 0) first = i; count++; }
                if (!count) continue;
                /* one row: ring + (0 + w) is ring + w; more: their sum first, in row order, then into the ring */
                double *c = count == 1 ? rb : tmp;
                if (count > 1) memset(tmp, 0, (size_t)n_post * sizeof(double));
                for (i64 i = first; i < n_pre; i++) {
                    if (!sb[i]) continue;
                    if (kind[q] == 1) {
                        const double *w = W[q] + i * n_post;
                        for (i64 j = 0; j < n_post; j++) c[j] += w[j];
                    } else {
                        for (i64 e = indptr[q][i]; e < indptr[q][i + 1]; e++) c[indices[q][e]] += data[q][e];
                    }
                }
                if (count > 1) for (i64 j = 0; j < n_post; j++) rb[j] += tmp[j];
            }
        }
        /* 4. STDP (one trial) */
        for (i64 q = 0; q < n_proj; q++) {
            if (!learn[q]) continue;
            i64 s = pre[q], tp = post[q], t_src = n_inputs + tp;
            i64 n_pre = s < n_inputs ? in_size[s] : size[s - n_inputs], n_post = size[tp];
            u8 pa = fired[s], qa = fired[t_src];
            const u8 *sp = spk[s], *sq = spk[t_src];
            double *xx = x[q], *yy = y[q], *w = W[q];
            if (x_live[q] || pa) { for (i64 i = 0; i < n_pre; i++) xx[i] *= dx[q]; x_live[q] = 1; }
            if (y_live[q] || qa) { for (i64 j = 0; j < n_post; j++) yy[j] *= dy[q]; y_live[q] = 1; }
            if (!(pa || qa)) continue;
            for (i64 i = 0; i < n_pre; i++) if (sp[i]) xx[i] += 1.0;
            i64 n_cols = 0;
            for (i64 j = 0; j < n_post; j++) if (sq[j]) { yy[j] += 1.0; cols[n_cols++] = j; }
            double ap = A_plus[q], am = A_minus[q], lo = w_min[q], hi = w_max[q];
            const u8 *m = mask[q];
            if (!clean[q]) { /* as written: every synapse, then the mask */
                for (i64 i = 0; i < n_pre; i++)
                    for (i64 j = 0; j < n_post; j++) {
                        double d = ap * (xx[i] * (double)sq[j]) - am * ((double)sp[i] * yy[j]);
                        double nw = clip(w[i * n_post + j] + d, lo, hi);
                        w[i * n_post + j] = nw * (double)m[i * n_post + j];
                    }
                clean[q] = 1;
                continue;
            }
            for (i64 i = 0; i < n_pre; i++) {
                double *wr = w + i * n_post;
                const u8 *mr = m + i * n_post;
                if (sp[i] && y_live[q]) { /* a pre spike: the whole row (a post trace all 0 changes nothing) */
                    double axp = ap * xx[i];
                    for (i64 j = 0; j < n_post; j++) {
                        double d = (sq[j] ? axp : 0.0) - am * yy[j];
                        double nw = clip(wr[j] + d, lo, hi);
                        wr[j] = full[q] ? nw : nw * (double)mr[j];
                    }
                } else if (n_cols) { /* the columns of post spikes */
                    double axp = ap * xx[i];
                    for (i64 c = 0; c < n_cols; c++) {
                        i64 j = cols[c];
                        double nw = clip(wr[j] + axp, lo, hi);
                        wr[j] = full[q] ? nw : nw * (double)mr[j];
                    }
                }
            }
        }
    }
    free(cols);
    return k_end;
}

/* A block's records, in the order ro_run wrote them, into each source's (trial, step, neuron) rows: row
 * cursor[src * trials + b] of dst[src] takes the next spike of trial b, numbered lo + b among the run's trials.
 * Records of one (source, trial) are in step order, and in neuron order within a step, so the rows are
 * sorted by (trial, step, neuron) when each trial's cursor starts after the rows of the trials before it. */
#define RO_SCATTER_PROTOTYPE void ro_scatter(const i32 *rec, i64 n, i64 trials, i64 lo, i64 **dst, i64 *cursor)

const char ro_scatter_signature[] = AS_TEXT(RO_SCATTER_PROTOTYPE);

RO_SCATTER_PROTOTYPE
{
    for (i64 r = 0; r < n;) {
        /* a run of records of one (source, trial) in one step: consecutive rows of its array */
        const i32 *o = rec + 4 * r;
        i32 src = o[0], b = o[1], k = o[2];
        i64 *c = cursor + (i64)src * trials + b, *d = dst[src] + 3 * *c, t = lo + b, m = 0;
        for (; r < n && o[0] == src && o[1] == b && o[2] == k; r++, o += 4, m++, d += 3) {
            d[0] = t; d[1] = k; d[2] = o[3];
        }
        *c += m;
    }
}
