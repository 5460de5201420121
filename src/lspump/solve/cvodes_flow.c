/* lspump flow-map driver with forward sensitivities and event handling (saltation matrices).

   Same SUNDIALS 2.x API and style as lspump/solve/cvodes_driver.c (the CVODES copy bundled in
   CasADi's wheel, no headers: prototypes declared by hand; constants from cvodes.h 2.x).
   Compiled in ONE translation unit after the CasADi-generated model code, which must define

     LSP_F    f(z, u, c)        scaled right-hand side, nx
     LSP_JAC  df/dz (z, u, c)   dense nx x nx, column-major
     LSP_JACC df/dc (z, u, c)   dense nx x nc, column-major
     LSP_SZ_ARG, LSP_SZ_RES, LSP_SZ_IW, LSP_SZ_W   work sizes (max over the three functions)

   Integrator: BDF + Newton, GMRES left-preconditioned by the LU of I - gamma J (exact AD
   Jacobian; one Krylov iteration when the preconditioner is current), stability limit
   detection. Sensitivities: CVodeSensInit(CV_STAGGERED) with a user sensitivity RHS
   s' = J(z) s (+ (df/dc) dc for the parameter direction), CVodeSensSStolerances and
   CVodeSetSensErrCon(TRUE).

   Switching surfaces g_k(z) = z[sidx[k]] - slev[k] (scaled units) are passed by the caller
   (x4 - x4_min, x4 - x4_max, x6, x6 - y_max, x4 - x_null, ...). At every root CVODES reports,
   the driver
     1. evaluates f just before and just after the surface: f at z with z[i] set to
        lev -/+ dir*d and lev -/+ dir*2d (d = nudge*(1+|lev|)), linearly extrapolated to the
        surface from each side (f(0^) ~ 2 f(d) - f(2d): exact for a RHS that is affine in z[i]
        on each side, as the penalty stops are);
     2. applies the saltation matrix S = I + (f+ - f-) e_i^T / f-_i to every sensitivity
        vector, s <- s + (f+ - f-) s_i / f-_i, and for the parameter sensitivity
        s_p <- s_p + (f+ - f-) (s_p,i - dlev/dp) / f-_i (the surface level may move with p);
        where f is continuous (kinks, contact release) f+ - f- = 0 and S = I;
     3. restarts the integrator (CVodeReInit + CVodeSensReInit) at the root.
   Per surface it counts up/down crossings and the time spent on each side.
*/
#include <math.h>
#include <string.h>
#include <stdlib.h>
#include <float.h>
typedef double realtype;
typedef int booleantype;
typedef struct _generic_N_Vector *N_Vector;
typedef int (*CVRhsFn)(realtype, N_Vector, N_Vector, void *);
typedef int (*CVRootFn)(realtype, N_Vector, realtype *, void *);
typedef int (*CVSensRhsFn)(int, realtype, N_Vector, N_Vector, N_Vector *, N_Vector *, void *,
                           N_Vector, N_Vector);
typedef int (*CVSpilsPrecSetupFn)(realtype, N_Vector, N_Vector, booleantype, booleantype *,
                                  realtype, void *, N_Vector, N_Vector, N_Vector);
typedef int (*CVSpilsPrecSolveFn)(realtype, N_Vector, N_Vector, N_Vector, N_Vector, realtype,
                                  realtype, int, void *, N_Vector);
typedef int (*CVSpilsJacTimesVecFn)(N_Vector, N_Vector, realtype, N_Vector, N_Vector, void *,
                                    N_Vector);
typedef void (*CVErrHandlerFn)(int, const char *, const char *, char *, void *);
extern void *CVodeCreate(int lmm, int iter);
extern int CVodeInit(void *mem, CVRhsFn f, realtype t0, N_Vector y0);
extern int CVodeReInit(void *mem, realtype t0, N_Vector y0);
extern int CVodeSStolerances(void *mem, realtype rtol, realtype atol);
extern int CVodeSetUserData(void *mem, void *data);
extern int CVodeSetMaxNumSteps(void *mem, long mxsteps);
extern int CVodeSetStabLimDet(void *mem, booleantype on);
extern int CVodeSetMaxOrd(void *mem, int maxord);
extern int CVodeSetStopTime(void *mem, realtype tstop);
extern int CVodeSetErrHandlerFn(void *mem, CVErrHandlerFn f, void *data);
extern int CVodeSetNoInactiveRootWarn(void *mem);
extern int CVodeRootInit(void *mem, int nrtfn, CVRootFn g);
extern int CVodeGetRootInfo(void *mem, int *rootsfound);
extern int CVodeSensInit(void *mem, int Ns, int ism, CVSensRhsFn fS, N_Vector *yS0);
extern int CVodeSensReInit(void *mem, int ism, N_Vector *yS0);
extern int CVodeSensSStolerances(void *mem, realtype reltolS, realtype *abstolS);
extern int CVodeSetSensErrCon(void *mem, booleantype errconS);
extern int CVodeGetSens(void *mem, realtype *tret, N_Vector *yS);
extern int CVSpgmr(void *mem, int pretype, int maxl);
extern int CVSpilsSetPreconditioner(void *mem, CVSpilsPrecSetupFn ps, CVSpilsPrecSolveFn pv);
extern int CVSpilsSetJacTimesVecFn(void *mem, CVSpilsJacTimesVecFn jtv);
extern int CVode(void *mem, realtype tout, N_Vector yout, realtype *tret, int itask);
extern int CVodeGetNumSteps(void *mem, long *n);
extern int CVodeGetNumRhsEvals(void *mem, long *n);
extern int CVodeGetNumLinSolvSetups(void *mem, long *n);
extern int CVodeGetNumErrTestFails(void *mem, long *n);
extern int CVodeGetNumStabLimOrderReds(void *mem, long *n);
extern int CVodeGetSensNumRhsEvals(void *mem, long *n);
extern int CVodeGetSensNumErrTestFails(void *mem, long *n);
extern void CVodeFree(void **mem);
extern N_Vector N_VNew_Serial(long n);
extern void N_VDestroy_Serial(N_Vector v);
extern N_Vector *N_VCloneVectorArray_Serial(int count, N_Vector w);
extern void N_VDestroyVectorArray_Serial(N_Vector *vs, int count);
extern realtype *N_VGetArrayPointer(N_Vector v);

#define CV_BDF 2
#define CV_NEWTON 2
#define CV_NORMAL 1
#define CV_STAGGERED 2
#define CV_TSTOP_RETURN 1
#define CV_ROOT_RETURN 2

#ifndef NXMAX
#define NXMAX 16
#endif
#ifndef NCMAX
#define NCMAX 128
#endif
#ifndef NSMAX
#define NSMAX 16
#endif
#define NSTAT 80
#define NLOG 6
#define JUMP_RTOL 1e-10 /* relative size of f+ - f- below which f counts as continuous */

typedef struct {
  int nx, nc, nsurf, ns, with_p;
  const double *c, *u, *dc;
  const int *sidx; const double *slev, *sdlev;
  double J[NXMAX * NXMAX];  /* Jacobian at the last preconditioner setup (column-major) */
  double LU[NXMAX * NXMAX];
  int piv[NXMAX];
  double Js[NXMAX * NXMAX]; /* Jacobian at the sensitivity-RHS point */
  double Jc[NXMAX * NCMAX]; /* df/dc at the sensitivity-RHS point */
  const double *arg[LSP_SZ_ARG]; double *res[LSP_SZ_RES];
  long long iw[LSP_SZ_IW + 1]; double w[LSP_SZ_W + 1];
} Ctx;

static int ev(Ctx *c, int which, const double *z, double *out) {
  c->arg[0] = z; c->arg[1] = c->u; c->arg[2] = c->c; c->res[0] = out;
  if (which == 0) return LSP_F(c->arg, c->res, c->iw, c->w, 0);
  if (which == 1) return LSP_JAC(c->arg, c->res, c->iw, c->w, 0);
  return LSP_JACC(c->arg, c->res, c->iw, c->w, 0);
}

static int rhs(realtype t, N_Vector y, N_Vector yd, void *ud) {
  Ctx *c = (Ctx *)ud;
  double *d = N_VGetArrayPointer(yd);
  if (ev(c, 0, N_VGetArrayPointer(y), d)) return -1;
  for (int i = 0; i < c->nx; i++) if (!isfinite(d[i])) return 1; /* recoverable */
  return 0;
}

/* s_i' = J(z) s_i; the parameter direction (last vector when with_p) adds (df/dc) dc */
static int srhs(int Ns, realtype t, N_Vector y, N_Vector yd, N_Vector *yS, N_Vector *ySd,
                void *ud, N_Vector t1, N_Vector t2) {
  Ctx *c = (Ctx *)ud; int n = c->nx;
  const double *z = N_VGetArrayPointer(y);
  if (ev(c, 1, z, c->Js)) return -1;
  for (int k = 0; k < Ns; k++) {
    const double *s = N_VGetArrayPointer(yS[k]); double *o = N_VGetArrayPointer(ySd[k]);
    for (int i = 0; i < n; i++) o[i] = 0.0;
    for (int j = 0; j < n; j++) { double sj = s[j]; if (sj != 0.0) for (int i = 0; i < n; i++) o[i] += c->Js[i + n * j] * sj; }
  }
  if (c->with_p) {
    if (ev(c, 2, z, c->Jc)) return -1;
    double *o = N_VGetArrayPointer(ySd[Ns - 1]);
    for (int j = 0; j < c->nc; j++) { double dj = c->dc[j]; if (dj != 0.0) for (int i = 0; i < n; i++) o[i] += c->Jc[i + n * j] * dj; }
  }
  for (int k = 0; k < Ns; k++) { double *o = N_VGetArrayPointer(ySd[k]); for (int i = 0; i < n; i++) if (!isfinite(o[i])) return 1; }
  return 0;
}

static int groot(realtype t, N_Vector y, realtype *g, void *ud) {
  Ctx *c = (Ctx *)ud; const double *z = N_VGetArrayPointer(y);
  for (int k = 0; k < c->nsurf; k++) g[k] = z[c->sidx[k]] - c->slev[k];
  return 0;
}

static int psetup(realtype t, N_Vector y, N_Vector fy, booleantype jok, booleantype *jcur,
                  realtype gamma, void *ud, N_Vector a, N_Vector b, N_Vector d) {
  Ctx *c = (Ctx *)ud; int n = c->nx;
  if (ev(c, 1, N_VGetArrayPointer(y), c->J)) return -1;
  *jcur = 1;
  return lsp_iteration_lu(c->J, gamma, n, c->LU, c->piv);
}

static int psolve(realtype t, N_Vector y, N_Vector fy, N_Vector r, N_Vector z, realtype gamma,
                  realtype delta, int lr, void *ud, N_Vector tmp) {
  Ctx *c = (Ctx *)ud; int n = c->nx;
  lsp_lu_solve(c->LU, c->piv, n, N_VGetArrayPointer(r), N_VGetArrayPointer(z));
  return 0;
}

static int jtimes(N_Vector v, N_Vector Jv, realtype t, N_Vector y, N_Vector fy, void *ud, N_Vector tmp) {
  Ctx *c = (Ctx *)ud; int n = c->nx;
  lsp_matvec(c->J, n, N_VGetArrayPointer(v), N_VGetArrayPointer(Jv));
  return 0;
}

static void quiet(int code, const char *m, const char *f, char *msg, void *d) {}

/* f on one side of surface k at state z (z[i] replaced), extrapolated to the surface */
static int side_f(Ctx *c, const double *z, int i, double lev, double off, double *out) {
  double zt[NXMAX], f1[NXMAX], f2[NXMAX];
  memcpy(zt, z, sizeof(double) * c->nx);
  zt[i] = lev + off; if (ev(c, 0, zt, f1)) return -1;
  zt[i] = lev + 2 * off; if (ev(c, 0, zt, f2)) return -1;
  for (int j = 0; j < c->nx; j++) out[j] = 2 * f1[j] - f2[j];
  return 0;
}

static void add_stats(void *mem, double *acc) {
  long v;
  CVodeGetNumSteps(mem, &v); acc[0] += v;
  CVodeGetNumRhsEvals(mem, &v); acc[1] += v;
  CVodeGetNumLinSolvSetups(mem, &v); acc[2] += v;
  CVodeGetNumStabLimOrderReds(mem, &v); acc[3] += v;
  CVodeGetNumErrTestFails(mem, &v); acc[8] += v;
}

/* Flow map of the scaled model over [0, T] with constant inputs u.

   nx, nc        states, constants (nc = length of cst and dc)
   z0, cst, u    initial scaled state, constants vector, inputs (A_o, omega_p, p_load)
   T             horizon [s] (> 0)
   rtol, atol    CVODES tolerances on the scaled state; the state sensitivities (columns of
                 dz/dz0) use (rtol, atol), the parameter sensitivity (rtol, atol_p)
   max_steps     budget of internal steps (whole call); max_events: budget of roots
   with_sens     0: state only; 1: also dz(T)/dz0 (nx sensitivities) in the error test;
                 2: the same sensitivities, the step size controlled by the state alone
                 (about half the steps; the sensitivities still follow the same corrector)
   dc            NULL, or the direction dc in constant space (nc): adds the sensitivity
                 dz(T)/dp = integral of s' = J s + (df/dc) dc (needs with_sens = 1)
   salt          1: apply the saltation update at roots; 0: restart only (for comparison)
   nsurf, sidx, slev, sdlev   surfaces g_k = z[sidx[k]] - slev[k]; sdlev[k] = d slev / dp
                 along dc (may be NULL: 0); nsurf = 0: no root finding
   nudge         relative side offset for evaluating f-/f+ (e.g. 1e-8)
   n_dense       number of dense output points on a uniform grid over [0, T] incl. both ends
                 (0: none); dense is n_dense x nx, row-major
   outputs       z_end (nx), S_end (nx*nx column-major, dz_end/dz0; may be NULL without sens),
                 dzdp_end (nx, may be NULL), f_end (nx: f(z_end)), dense (or NULL)
   event_log     max_log rows of NLOG = 6 doubles (t, k, dir, f-_i, max|f+ - f-|, applied)
   stats         NSTAT = 80 doubles:
                   0 steps  1 rhs evals  2 lin. setups  3 STALD order reductions  4 flag
                   5 t reached  6 events  7 sens-rhs evals  8 error-test fails
                   9 integrator (re)starts  10 min |f-_i| over events with a jump
                   11 events with |f-_i| < 1e-14 (saltation skipped)  12 side mismatches
                   (a crossing CVODES did not report)  13 dense points written
                   14 sens error-test fails  15 roots within 1e-12 s of the previous root
                   16 + 4k + {0,1,2,3}: surface k up-crossings, down-crossings,
                      time with g_k < 0, time with g_k > 0
   Returns 0 on success, the CVODES flag (< 0) or -100 (bad sizes) / -101 (too many events) /
   -102 (step budget). */
int lspump_flow(int nx, int nc, const double *z0, const double *cst, const double *u, double T,
                double rtol, double atol, double atol_p, long max_steps, long max_events,
                int with_sens, const double *dc, int salt,
                int nsurf, const int *sidx, const double *slev, const double *sdlev,
                double nudge, int n_dense,
                double *z_end, double *S_end, double *dzdp_end, double *f_end, double *dense,
                int max_log, double *event_log, double *stats) {
  for (int i = 0; i < NSTAT; i++) stats[i] = 0.0;
  if (nx > NXMAX || nc > NCMAX || nsurf > NSMAX || nx < 1 || !(T > 0)) { stats[4] = -100; return -100; }
  Ctx *c = (Ctx *)calloc(1, sizeof(Ctx));
  if (!c) return -100;
  double zeros[NSMAX] = {0};
  c->nx = nx; c->nc = nc; c->c = cst; c->u = u; c->dc = dc;
  c->with_p = (with_sens && dc != NULL);
  c->ns = with_sens ? nx + c->with_p : 0;
  c->nsurf = nsurf; c->sidx = sidx; c->slev = slev; c->sdlev = sdlev ? sdlev : zeros;
  int ns = c->ns;
  N_Vector y = N_VNew_Serial(nx);
  double *yv = N_VGetArrayPointer(y);
  memcpy(yv, z0, sizeof(double) * nx);
  N_Vector *yS = NULL;
  double atolS[NXMAX + 1];
  if (ns) {
    yS = N_VCloneVectorArray_Serial(ns, y);
    for (int k = 0; k < ns; k++) {
      double *s = N_VGetArrayPointer(yS[k]);
      for (int i = 0; i < nx; i++) s[i] = (k < nx && i == k) ? 1.0 : 0.0;
      atolS[k] = (k < nx) ? atol : atol_p;
    }
  }
  int side[NSMAX];
  double ftmp[NXMAX];
  ev(c, 0, yv, ftmp);
  for (int k = 0; k < nsurf; k++) {
    double g = yv[sidx[k]] - slev[k];
    side[k] = g > 0 ? 1 : (g < 0 ? -1 : (ftmp[sidx[k]] >= 0 ? 1 : -1));
  }
  void *mem = CVodeCreate(CV_BDF, CV_NEWTON);
  int flag = CVodeInit(mem, rhs, 0.0, y);
  if (!flag) flag = CVodeSetErrHandlerFn(mem, quiet, 0);
  if (!flag) flag = CVodeSStolerances(mem, rtol, atol);
  if (!flag) flag = CVodeSetUserData(mem, c);
  if (!flag) flag = CVodeSetMaxNumSteps(mem, max_steps);
  if (!flag) flag = CVodeSetStabLimDet(mem, 1);
  if (!flag) flag = CVodeSetMaxOrd(mem, 5);
  if (!flag) flag = CVSpgmr(mem, 1 /*PREC_LEFT*/, 5);
  if (!flag) flag = CVSpilsSetPreconditioner(mem, psetup, psolve);
  if (!flag) flag = CVSpilsSetJacTimesVecFn(mem, jtimes);
  if (!flag) flag = CVodeSetStopTime(mem, T);
  if (!flag && nsurf > 0) flag = CVodeRootInit(mem, nsurf, groot);
  if (!flag && nsurf > 0) flag = CVodeSetNoInactiveRootWarn(mem);
  if (!flag && ns) flag = CVodeSensInit(mem, ns, CV_STAGGERED, srhs, yS);
  if (!flag && ns) flag = CVodeSensSStolerances(mem, rtol, atolS);
  if (!flag && ns) flag = CVodeSetSensErrCon(mem, with_sens == 1);
  double acc[NSTAT] = {0};
  double tret = 0.0, tprev = 0.0, tlastroot = -1.0;
  int kd = 0;
  long nev = 0, nlog = 0;
  stats[9] = 1; stats[10] = INFINITY;
  if (dense && n_dense > 0) { memcpy(dense, yv, sizeof(double) * nx); kd = 1; }
  double tclose = 1e-13 * (T > 1 ? T : 1);
  int done = 0, ys_current = 1; /* yS holds the sensitivities at tret */
  while (!flag && !done) {
    double tout = (dense && n_dense > 1 && kd < n_dense) ? T * kd / (n_dense - 1) : T;
    if (kd == n_dense - 1 || !dense || n_dense < 2) tout = T;
    if (tout - tret <= tclose) { /* root (restart) essentially at the output time */
      if (dense && kd < n_dense) { memcpy(dense + (size_t)kd * nx, yv, sizeof(double) * nx); kd++; }
      if (tout >= T) done = 1;
      continue;
    }
    int r = CVode(mem, tout, y, &tret, CV_NORMAL);
    if (r < 0) { flag = r; break; }
    { /* time on each side, and a check that no crossing went unreported */
      double dt = tret - tprev;
      for (int k = 0; k < nsurf; k++) acc[16 + 4 * k + (side[k] < 0 ? 2 : 3)] += dt;
      tprev = tret;
    }
    if (r == CV_ROOT_RETURN) {
      int rf[NSMAX];
      CVodeGetRootInfo(mem, rf);
      if (ns) { double tt; CVodeGetSens(mem, &tt, yS); }
      ys_current = 1;
      if (tlastroot >= 0 && tret - tlastroot < 1e-12) acc[15] += 1;
      tlastroot = tret;
      for (int k = 0; k < nsurf; k++) {
        if (!rf[k]) continue;
        int dir = rf[k] > 0 ? 1 : -1, i = sidx[k];
        nev++;
        acc[16 + 4 * k + (dir > 0 ? 0 : 1)] += 1;
        side[k] = dir;
        double lev = slev[k], d = nudge * (1.0 + fabs(lev));
        double fm[NXMAX], fp[NXMAX], jump = 0.0;
        if (side_f(c, yv, i, lev, -dir * d, fm) || side_f(c, yv, i, lev, dir * d, fp)) { flag = -8; break; }
        for (int j = 0; j < nx; j++) { fp[j] -= fm[j]; if (fabs(fp[j]) > jump) jump = fabs(fp[j]); }
        double den = fm[i];
        /* a jump at the rounding level of f is no jump (kink surfaces, contact release):
           applying it would divide rounding noise by a possibly tiny normal velocity */
        double fsc = 0.0; for (int j = 0; j < nx; j++) if (fabs(fm[j]) > fsc) fsc = fabs(fm[j]);
        int isjump = jump > JUMP_RTOL * (fsc > 1 ? fsc : 1);
        int apply = salt && ns && isjump;
        if (isjump && fabs(den) < stats[10]) stats[10] = fabs(den);
        if (apply && fabs(den) < 1e-14) { acc[11] += 1; apply = 0; }
        if (apply) {
          for (int q = 0; q < ns; q++) {
            double *s = N_VGetArrayPointer(yS[q]);
            double a = s[i] - ((c->with_p && q == ns - 1) ? c->sdlev[k] : 0.0);
            a /= den;
            for (int j = 0; j < nx; j++) s[j] += fp[j] * a;
          }
        }
        if (event_log && nlog < max_log) {
          double *L = event_log + NLOG * nlog++;
          L[0] = tret; L[1] = k; L[2] = dir; L[3] = den; L[4] = jump; L[5] = apply;
        }
      }
      if (flag) break;
      if (nev > max_events) { flag = -101; break; }
      add_stats(mem, acc);
      if (acc[0] > (double)max_steps) { flag = -102; break; }
      flag = CVodeReInit(mem, tret, y);
      if (!flag && ns) flag = CVodeSensReInit(mem, CV_STAGGERED, yS);
      if (!flag && ns) flag = CVodeSensSStolerances(mem, rtol, atolS);
      if (!flag) flag = CVodeSetStopTime(mem, T);
      acc[9] += 1;
      continue;
    }
    /* an output time (or the stop time) reached */
    ys_current = 0;
    for (int k = 0; k < nsurf; k++) {
      double g = yv[sidx[k]] - slev[k];
      if ((g > 0 && side[k] < 0) || (g < 0 && side[k] > 0)) { acc[12] += 1; side[k] = g > 0 ? 1 : -1; }
    }
    if (dense && kd < n_dense) { memcpy(dense + (size_t)kd * nx, yv, sizeof(double) * nx); kd++; }
    if (tout >= T || r == CV_TSTOP_RETURN) done = 1;
  }
  if (mem) {
    long v;
    add_stats(mem, acc);
    if (ns) { CVodeGetSensNumRhsEvals(mem, &v); acc[7] += v; CVodeGetSensNumErrTestFails(mem, &v); acc[14] += v; }
  }
  memcpy(z_end, yv, sizeof(double) * nx);
  if (f_end) ev(c, 0, yv, f_end);
  if (ns && !flag) {
    double tt;
    if (!ys_current) CVodeGetSens(mem, &tt, yS);
    {
      for (int j = 0; j < nx && S_end; j++) memcpy(S_end + (size_t)nx * j, N_VGetArrayPointer(yS[j]), sizeof(double) * nx);
      if (c->with_p && dzdp_end) memcpy(dzdp_end, N_VGetArrayPointer(yS[nx]), sizeof(double) * nx);
    }
  }
  for (int i = 0; i < NSTAT; i++) if (i != 9 && i != 10) stats[i] += acc[i];
  stats[9] += acc[9];
  stats[4] = flag; stats[5] = tret; stats[6] = nev; stats[13] = kd;
  if (!isfinite(stats[10])) stats[10] = -1;
  CVodeFree(&mem);
  if (yS) N_VDestroyVectorArray_Serial(yS, ns);
  N_VDestroy_Serial(y); free(c);
  return flag;
}
