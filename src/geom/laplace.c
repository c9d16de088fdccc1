#define _POSIX_C_SOURCE 200809L
#include "geom/laplace.h"

#ifdef T2S_HAVE_OPENBLAS
/* OpenBLAS extensions (cblas.h pulls in a second BLAS prototype set; declare just these). */
void openblas_set_num_threads(int n);
int openblas_get_num_threads(void);
#endif

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <arpack/arpack.h>
#include <cholmod.h>

#include "core/algo_versions.h"
#include "core/clock.h"
#include "core/fs.h"
#include "core/hash.h"
#include "core/log.h"
#include "core/union_find.h"

void t2s_lb_opts_default(t2s_lb_opts *o)
{
    o->nev = 128;
    o->tol = 1e-10;
    o->shift_rel = 1e-2;
    o->ncv = 0;
}

void t2s_lb_free(t2s_lb *lb)
{
    free(lb->evals);
    free(lb->evecs);
    memset(lb, 0, sizeof *lb);
}

void t2s_lb_ops_free(t2s_lb_ops *o)
{
    free(o->colptr); free(o->row); free(o->val); free(o->mass);
    memset(o, 0, sizeof *o);
}

typedef struct trip { uint32_t r, c; double v; } trip;

static int trip_cmp(const void *a, const void *b)
{
    const trip *x = a, *y = b;
    if (x->c != y->c) return x->c < y->c ? -1 : 1;
    return x->r < y->r ? -1 : x->r > y->r;
}

/* Clamped cotangent of the angle between u and v. */
static double cot_clamped(const double *u, const double *v)
{
    double d = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
    double s = sqrt(cx * cx + cy * cy + cz * cz);
    if (!(s > 0)) return d >= 0 ? T2S_LB_COT_MAX : -T2S_LB_COT_MAX;
    double c = d / s;
    if (c > T2S_LB_COT_MAX) c = T2S_LB_COT_MAX;
    if (c < -T2S_LB_COT_MAX) c = -T2S_LB_COT_MAX;
    return c;
}

t2s_status t2s_lb_ops_build(const t2s_mesh *m, t2s_lb_ops *ops)
{
    memset(ops, 0, sizeof *ops);
    uint32_t n = m->nv, nf = m->nf;
    size_t nt = (size_t)nf * 12; /* 3 edges x (2 off-diagonal + 2 diagonal) */
    trip *t = malloc(sizeof(trip) * (nt + 1));
    ops->mass = calloc(n ? n : 1, sizeof(double));
    if (!t || !ops->mass) { free(t); t2s_lb_ops_free(ops); return t2s_fail(T2S_E_RUNTIME, "out of memory for the Laplacian"); }
    ops->n = n;
    size_t k = 0;
    for (uint32_t f = 0; f < nf; f++) {
        const uint32_t *v = m->tri + 3 * f;
        double p[3][3];
        for (int i = 0; i < 3; i++)
            for (int d = 0; d < 3; d++) p[i][d] = m->pos[3 * v[i] + d];
        double e1[3], e2[3];
        for (int d = 0; d < 3; d++) { e1[d] = p[1][d] - p[0][d]; e2[d] = p[2][d] - p[0][d]; }
        double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2], cz = e1[0] * e2[1] - e1[1] * e2[0];
        double area = 0.5 * sqrt(cx * cx + cy * cy + cz * cz);
        for (int i = 0; i < 3; i++) ops->mass[v[i]] += area / 3.0;
        for (int c = 0; c < 3; c++) {
            /* corner c, opposite edge (i, j) */
            int i = (c + 1) % 3, j = (c + 2) % 3;
            double u[3], w[3];
            for (int d = 0; d < 3; d++) { u[d] = p[i][d] - p[c][d]; w[d] = p[j][d] - p[c][d]; }
            double wgt = 0.5 * cot_clamped(u, w);
            uint32_t a = v[i], b = v[j];
            t[k++] = (trip){ a, b, -wgt };
            t[k++] = (trip){ b, a, -wgt };
            t[k++] = (trip){ a, a, wgt };
            t[k++] = (trip){ b, b, wgt };
        }
    }
    qsort(t, k, sizeof(trip), trip_cmp);
    size_t nnz = 0;
    for (size_t i = 0; i < k; i++)
        if (i == 0 || t[i].r != t[i - 1].r || t[i].c != t[i - 1].c) nnz++;
    ops->colptr = calloc((size_t)n + 1, sizeof(uint32_t));
    ops->row = malloc(sizeof(uint32_t) * (nnz + 1));
    ops->val = malloc(sizeof(double) * (nnz + 1));
    if (!ops->colptr || !ops->row || !ops->val) { free(t); t2s_lb_ops_free(ops); return T2S_NOMEM("allocation"); }
    size_t z = 0;
    for (size_t i = 0; i < k; i++) {
        if (i == 0 || t[i].r != t[i - 1].r || t[i].c != t[i - 1].c) {
            ops->row[z] = t[i].r;
            ops->val[z] = t[i].v;
            ops->colptr[t[i].c + 1]++;
            z++;
        } else {
            ops->val[z - 1] += t[i].v;
        }
    }
    for (uint32_t c = 0; c < n; c++) ops->colptr[c + 1] += ops->colptr[c];
    free(t);
    return T2S_OK;
}

void t2s_lb_ops_apply_L(const t2s_lb_ops *o, const double *x, double *y)
{
    /* symmetric: column c gives y[row] += val * x[c] */
    for (uint32_t i = 0; i < o->n; i++) y[i] = 0;
    for (uint32_t c = 0; c < o->n; c++)
        for (uint32_t z = o->colptr[c]; z < o->colptr[c + 1]; z++) y[o->row[z]] += o->val[z] * x[c];
}

typedef struct evsort { double v; int j; } evsort;
static int evsort_cmp(const void *a, const void *b)
{
    const evsort *x = a, *y = b;
    return x->v < y->v ? -1 : x->v > y->v;
}

t2s_status t2s_lb_compute(const t2s_mesh *mesh, const t2s_lb_opts *opts, t2s_lb *out)
{
    memset(out, 0, sizeof *out);
    t2s_lb_opts o;
    if (opts) o = *opts; else t2s_lb_opts_default(&o);
    T2S_TRY(t2s_mesh_validate(mesh, "eigenfunctions"));
    double t0 = t2s_now_s();
    t2s_status st = T2S_OK;

    /* Work on referenced vertices only: an isolated vertex would be a zero-mass component. */
    uint32_t nv = mesh->nv;
    uint32_t *vmap = malloc(sizeof(uint32_t) * nv), *vinv = malloc(sizeof(uint32_t) * nv);
    t2s_mesh sub = { 0 };
    sub.tri = malloc(sizeof(uint32_t) * 3 * mesh->nf);
    if (!vmap || !vinv || !sub.tri) { free(vmap); free(vinv); free(sub.tri); return T2S_NOMEM("allocation"); }
    for (uint32_t i = 0; i < nv; i++) vmap[i] = UINT32_MAX;
    uint32_t n = 0;
    for (uint32_t t = 0; t < 3 * mesh->nf; t++)
        if (vmap[mesh->tri[t]] == UINT32_MAX) vmap[mesh->tri[t]] = 0;
    for (uint32_t i = 0; i < nv; i++)
        if (vmap[i] == 0) { vinv[n] = i; vmap[i] = n++; }
    sub.pos = malloc(sizeof(float) * 3 * n);
    if (!sub.pos) { free(vmap); free(vinv); free(sub.tri); return T2S_NOMEM("allocation"); }
    for (uint32_t i = 0; i < n; i++) memcpy(sub.pos + 3 * i, mesh->pos + 3 * vinv[i], sizeof(float) * 3);
    for (uint32_t t = 0; t < 3 * mesh->nf; t++) sub.tri[t] = vmap[mesh->tri[t]];
    sub.nv = n;
    sub.nf = mesh->nf;

    t2s_lb_ops ops = { 0 };
    cholmod_common cc;
    int cc_started = 0;
    cholmod_sparse *A = NULL;
    cholmod_factor *F = NULL;
    cholmod_dense *B = NULL, *X = NULL, *Y = NULL, *E = NULL;
    double *resid = NULL, *V = NULL, *workd = NULL, *workl = NULL, *d = NULL;
    int *select = NULL;
    uint32_t *comp = NULL;

#ifdef T2S_HAVE_OPENBLAS
    int blas_threads = 0; /* non-zero while the Lanczos loop runs single-threaded */
#endif
    if (n < 3) { st = t2s_fail(T2S_E_INPUT, "eigenfunctions: mesh has only %u used vertices", n); goto done; }
    if ((st = t2s_lb_ops_build(&sub, &ops)) != T2S_OK) goto done;
    double total_area = 0;
    for (uint32_t i = 0; i < n; i++) total_area += ops.mass[i];
    if (!(total_area > 0)) { st = t2s_fail(T2S_E_INPUT, "eigenfunctions: mesh has zero area"); goto done; }
    for (uint32_t i = 0; i < n; i++) /* degenerate-only vertices: keep M positive definite */
        if (!(ops.mass[i] > 1e-12 * total_area / n)) ops.mass[i] = 1e-12 * total_area / n;

    /* components (vertex connectivity) */
    comp = malloc(sizeof(uint32_t) * n);
    if (!comp) { st = T2S_NOMEM("allocation"); goto done; }
    t2s_uf_init(comp, n);
    for (uint32_t f = 0; f < sub.nf; f++) {
        uint32_t a = sub.tri[3 * f];
        for (int k = 1; k < 3; k++) a = t2s_uf_union(comp, a, sub.tri[3 * f + k]);
    }
    uint32_t ncomp = 0;
    for (uint32_t i = 0; i < n; i++) comp[i] = t2s_uf_find(comp, i); /* roots are the smallest index */
    for (uint32_t i = 0; i < n; i++) /* number components by first vertex; roots come first */
        comp[i] = comp[i] == i ? (ncomp++ | 0x80000000u) : comp[i];
    for (uint32_t i = 0; i < n; i++)
        comp[i] = (comp[i] & 0x80000000u) ? (comp[i] & 0x7fffffffu) : (comp[comp[i]] & 0x7fffffffu);

    uint32_t nev = o.nev ? o.nev : 1;
    if (nev > n - 1) nev = n - 1;
    /* ncv ~ 1.5 nev: fewer Lanczos vectors cost restarts, more cost reorthogonalisation (n ncv^2);
     * measured on a 60k-vertex torus, 1.5 nev + 8 is the fastest. */
    uint32_t ncv = o.ncv ? o.ncv : (nev + nev / 2 + 8 > nev + 20 ? nev + nev / 2 + 8 : nev + 20);
    if (ncv > n) ncv = n;
    if (ncv <= nev) { nev = ncv - 1; }
    double sigma = -o.shift_rel / total_area;

    /* CHOLMOD: lower triangle of A = L - sigma M */
    cholmod_start(&cc);
    cc_started = 1;
    cc.supernodal = CHOLMOD_AUTO;
    cc.print = 0;
    {
        size_t nnz_low = 0;
        for (uint32_t c = 0; c < n; c++)
            for (uint32_t z = ops.colptr[c]; z < ops.colptr[c + 1]; z++)
                if (ops.row[z] >= c) nnz_low++;
        A = cholmod_allocate_sparse(n, n, nnz_low, 1, 1, -1, CHOLMOD_REAL, &cc);
        if (!A) { st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: CHOLMOD could not allocate %u x %u", n, n); goto done; }
        int *Ap = A->p, *Ai = A->i;
        double *Ax = A->x;
        size_t q = 0;
        for (uint32_t c = 0; c < n; c++) {
            Ap[c] = (int)q;
            for (uint32_t z = ops.colptr[c]; z < ops.colptr[c + 1]; z++) {
                if (ops.row[z] < c) continue;
                Ai[q] = (int)ops.row[z];
                Ax[q] = ops.val[z] - (ops.row[z] == c ? sigma * ops.mass[c] : 0.0);
                q++;
            }
        }
        Ap[n] = (int)q;
    }
    double tf = t2s_now_s();
    F = cholmod_analyze(A, &cc);
    if (!F || !cholmod_factorize(A, F, &cc) || cc.status != CHOLMOD_OK) {
        st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: CHOLMOD factorisation of L - sigma M failed (status %d)", cc.status);
        goto done;
    }
    out->seconds_factor = t2s_now_s() - tf;
    B = cholmod_zeros(n, 1, CHOLMOD_REAL, &cc);
    if (!B) { st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: out of memory"); goto done; }

    /* ARPACK reverse communication, mode 3 (shift-invert, generalized, B = M). */
    int lworkl = (int)(ncv * (ncv + 8));
    resid = malloc(sizeof(double) * n);
    V = malloc(sizeof(double) * (size_t)n * ncv);
    workd = malloc(sizeof(double) * 3 * (size_t)n);
    workl = malloc(sizeof(double) * (size_t)lworkl);
    d = malloc(sizeof(double) * ncv);
    select = calloc(ncv, sizeof(int));
    if (!resid || !V || !workd || !workl || !d || !select) {
        st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: out of memory for %u Lanczos vectors of %u", ncv, n);
        goto done;
    }
    /* deterministic start vector, smooth-ish and not orthogonal to anything in particular */
    for (uint32_t i = 0; i < n; i++) resid[i] = 1.0 + 0.5 * sin(1.0 + 12.9898 * i);
    a_int ido = 0, info = 1;
    a_int iparam[11] = { 0 }, ipntr[14] = { 0 };
    iparam[0] = 1;
    iparam[2] = 1000;
    iparam[6] = 3;
    int solves = 0;
    double t_solve = 0, t_arp0 = t2s_now_s();
#ifdef T2S_HAVE_OPENBLAS
    /* The Lanczos loop is single-vector triangular solves and ARPACK's reorthogonalisation:
     * BLAS-2 work where OpenBLAS threads only spin against each other (measured: most of the
     * time in sched_yield on 2 cores). One thread for the loop; restored afterwards. */
    blas_threads = openblas_get_num_threads();
    openblas_set_num_threads(1);
#endif
    for (;;) {
        dsaupd_c(&ido, "G", (a_int)n, "LM", (a_int)nev, o.tol, resid, (a_int)ncv, V, (a_int)n, iparam, ipntr, workd, workl,
                 lworkl, &info);
        if (ido == -1 || ido == 1) {
            double *x = workd + ipntr[0] - 1, *y = workd + ipntr[1] - 1;
            double *b = B->x;
            if (ido == -1) for (uint32_t i = 0; i < n; i++) b[i] = ops.mass[i] * x[i];
            else memcpy(b, workd + ipntr[2] - 1, sizeof(double) * n);
            double ts = t2s_now_s();
            int ok = cholmod_solve2(CHOLMOD_A, F, B, NULL, &X, NULL, &Y, &E, &cc);
            t_solve += t2s_now_s() - ts;
            if (!ok) {
                st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: CHOLMOD solve failed");
                goto done;
            }
            memcpy(y, X->x, sizeof(double) * n);
            solves++;
        } else if (ido == 2) {
            double *x = workd + ipntr[0] - 1, *y = workd + ipntr[1] - 1;
            for (uint32_t i = 0; i < n; i++) y[i] = ops.mass[i] * x[i];
        } else {
            break;
        }
    }
#ifdef T2S_HAVE_OPENBLAS
    openblas_set_num_threads(blas_threads);
    blas_threads = 0;
#endif
    double t_arp = t2s_now_s() - t_arp0;
    out->arpack_iterations = (int)iparam[2];
    out->arpack_solves = solves;
    if (info < 0 || (info != 0 && info != 1)) {
        st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: ARPACK dsaupd failed (info %d)", (int)info);
        goto done;
    }
    if (info == 1) T2S_WARN("eigenfunctions: ARPACK hit the iteration limit; %d of %u converged", (int)iparam[4], nev);
    a_int nconv = iparam[4];
    if (nconv < (a_int)nev) {
        st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: only %d of %u eigenpairs converged", (int)nconv, nev);
        goto done;
    }
    dseupd_c(1, "A", select, d, V, (a_int)n, sigma, "G", (a_int)n, "LM", (a_int)nev, o.tol, resid, (a_int)ncv, V, (a_int)n,
             iparam, ipntr, workd, workl, lworkl, &info);
    if (info != 0) { st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: ARPACK dseupd failed (info %d)", (int)info); goto done; }
    T2S_DEBUG("eigenfunctions: n %u nev %u ncv %u: factor %.3f s, %d solves %.3f s, Lanczos %.3f s, Ritz vectors %.3f s",
              n, nev, ncv, out->seconds_factor, solves, t_solve, t_arp, t2s_now_s() - t_arp0 - t_arp);

    /* Sort ascending, replace the null space by component indicators, fix signs. */
    evsort *ord = malloc(sizeof(evsort) * nev);
    out->evals = malloc(sizeof(double) * nev);
    out->evecs = calloc((size_t)nev * nv, sizeof(float));
    double *carea = calloc(ncomp, sizeof(double));
    if (!ord || !out->evals || !out->evecs || !carea) {
        free(ord); free(carea);
        st = t2s_fail(T2S_E_RUNTIME, "eigenfunctions: out of memory");
        goto done;
    }
    for (uint32_t j = 0; j < nev; j++) ord[j] = (evsort){ d[j], (int)j };
    qsort(ord, nev, sizeof(evsort), evsort_cmp);
    for (uint32_t i = 0; i < n; i++) carea[comp[i]] += ops.mass[i];
    uint32_t nnull = ncomp < nev ? ncomp : nev;
    if (nnull < nev && ord[nnull].v < 1e-8 * (ord[nev - 1].v > 0 ? ord[nev - 1].v : 1))
        T2S_WARN("eigenfunctions: more near-zero eigenvalues than the %u components", ncomp);
    for (uint32_t j = 0; j < nev; j++) {
        float *dst = out->evecs + (size_t)j * nv;
        if (j < nnull) {
            /* components numbered by first vertex: indicator of component j */
            out->evals[j] = 0.0;
            float val = (float)(1.0 / sqrt(carea[j]));
            for (uint32_t i = 0; i < n; i++)
                if (comp[i] == j) dst[vinv[i]] = val;
            continue;
        }
        const double *phi = V + (size_t)ord[j].j * n;
        out->evals[j] = ord[j].v;
        double m3 = 0, a3 = 0, m1 = 0;
        for (uint32_t i = 0; i < n; i++) {
            double p = phi[i], w = ops.mass[i];
            m3 += w * p * p * p;
            a3 += w * fabs(p * p * p);
            const float *x = sub.pos + 3 * i;
            m1 += w * p * (x[0] + 2.0 * x[1] + 3.0 * x[2]);
        }
        double sgn = 1;
        if (fabs(m3) > 1e-6 * a3) sgn = m3 < 0 ? -1 : 1;
        else if (m1 != 0) sgn = m1 < 0 ? -1 : 1;
        for (uint32_t i = 0; i < n; i++) dst[vinv[i]] = (float)(sgn * phi[i]);
    }
    free(ord);
    free(carea);
    out->nv = nv;
    out->nev = nev;
    out->ncomp = ncomp;

done:
#ifdef T2S_HAVE_OPENBLAS
    if (blas_threads) openblas_set_num_threads(blas_threads);
#endif
    if (cc_started) {
        cholmod_free_dense(&B, &cc);
        cholmod_free_dense(&X, &cc);
        cholmod_free_dense(&Y, &cc);
        cholmod_free_dense(&E, &cc);
        cholmod_free_factor(&F, &cc);
        cholmod_free_sparse(&A, &cc);
        cholmod_finish(&cc);
    }
    free(resid); free(V); free(workd); free(workl); free(d); free(select); free(comp);
    t2s_lb_ops_free(&ops);
    free(vmap); free(vinv); free(sub.pos); free(sub.tri);
    if (st != T2S_OK) t2s_lb_free(out);
    else out->seconds_total = t2s_now_s() - t0;
    return st;
}

void t2s_lb_features(const t2s_lb *lb, uint32_t width, float *out)
{
    memset(out, 0, sizeof(float) * (size_t)lb->nv * width);
    uint32_t nj = lb->nev < width ? lb->nev : width;
    for (uint32_t j = 0; j < nj; j++) {
        const float *phi = lb->evecs + (size_t)j * lb->nv;
        float mx = 0;
        for (uint32_t i = 0; i < lb->nv; i++)
            if (fabsf(phi[i]) > mx) mx = fabsf(phi[i]);
        float s = mx > 0 ? 1.0f / mx : 0.0f;
        for (uint32_t i = 0; i < lb->nv; i++) {
            float v = phi[i] * s;
            out[(size_t)i * width + j] = v > 1 ? 1 : v < -1 ? -1 : v;
        }
    }
}

/* ---- cache ---- */
#define LB_MAGIC "T2SLB001"

static uint64_t lb_key(const t2s_mesh *m, const t2s_lb_opts *o)
{
    uint64_t h = t2s_hash64(t2s_cache_key("eigen", T2S_ALGO_EIGEN), LB_MAGIC, 8);
    h = t2s_hash64(h, &m->nv, sizeof m->nv);
    h = t2s_hash64(h, &m->nf, sizeof m->nf);
    h = t2s_hash64(h, m->pos, sizeof(float) * 3 * m->nv);
    h = t2s_hash64(h, m->tri, sizeof(uint32_t) * 3 * m->nf);
    h = t2s_hash64(h, &o->nev, sizeof o->nev);
    h = t2s_hash64(h, &o->tol, sizeof o->tol);
    h = t2s_hash64(h, &o->shift_rel, sizeof o->shift_rel);
    return h;
}

t2s_status t2s_lb_compute_cached(const t2s_mesh *m, const t2s_lb_opts *opts, t2s_lb *out)
{
    t2s_lb_opts o;
    if (opts) o = *opts; else t2s_lb_opts_default(&o);
    T2S_TRY(t2s_mesh_validate(m, "eigenfunctions"));
    char dir[1024], path[1200];
    int have_dir = t2s_cache_dir("geom", dir, sizeof dir);
    if (have_dir) {
        snprintf(path, sizeof path, "%s/lb-%016llx.bin", dir, (unsigned long long)lb_key(m, &o));
        char *data = NULL;
        size_t size = 0;
        FILE *f = fopen(path, "rb");
        if (f) {
            fclose(f);
            if (t2s_read_file(path, &data, &size) == T2S_OK && size >= 8 + 12) {
                uint32_t hdr[3];
                memcpy(hdr, data + 8, sizeof hdr);
                size_t want = 8 + 12 + sizeof(double) * hdr[1] + sizeof(float) * (size_t)hdr[1] * hdr[0];
                if (!memcmp(data, LB_MAGIC, 8) && hdr[0] == m->nv && size == want) {
                    memset(out, 0, sizeof *out);
                    out->nv = hdr[0]; out->nev = hdr[1]; out->ncomp = hdr[2];
                    out->evals = malloc(sizeof(double) * out->nev);
                    out->evecs = malloc(sizeof(float) * (size_t)out->nev * out->nv);
                    if (out->evals && out->evecs) {
                        memcpy(out->evals, data + 20, sizeof(double) * out->nev);
                        memcpy(out->evecs, data + 20 + sizeof(double) * out->nev, sizeof(float) * (size_t)out->nev * out->nv);
                        out->from_cache = 1;
                        free(data);
                        return T2S_OK;
                    }
                    t2s_lb_free(out);
                }
            }
            free(data);
            T2S_WARN("eigenfunctions: ignoring unreadable cache file %s", path);
        }
    }
    T2S_TRY(t2s_lb_compute(m, &o, out));
    if (have_dir) {
        size_t size = 20 + sizeof(double) * out->nev + sizeof(float) * (size_t)out->nev * out->nv;
        char *buf = malloc(size);
        if (buf) {
            uint32_t hdr[3] = { out->nv, out->nev, out->ncomp };
            memcpy(buf, LB_MAGIC, 8);
            memcpy(buf + 8, hdr, 12);
            memcpy(buf + 20, out->evals, sizeof(double) * out->nev);
            memcpy(buf + 20 + sizeof(double) * out->nev, out->evecs, sizeof(float) * (size_t)out->nev * out->nv);
            if (t2s_write_file_atomic(path, buf, size) != T2S_OK)
                T2S_WARN("eigenfunctions: could not write cache %s: %s", path, t2s_last_error());
            free(buf);
        }
    }
    return T2S_OK;
}
