/* lspump FMU core, shared by the FMI 2.0 and FMI 3.0 wrappers (model exchange).
 *
 * Appended by lspump.export.fmu to the CasADi-generated C code of the model, which provides
 *   lsp_f(x, u, c)   -> dx/dt            (Eqs. 4-22)
 *   lsp_y(x, u, c)   -> output signals   (swash angle Eq. 7, margin, flows, force, torque)
 *   lsp_jac(x, u, c) -> d[dx/dt; y]/d[x; u_fmu], dense, column-major (exact AD Jacobian)
 * and by the #defines of the build (sizes, defaults, value-reference layout, GUID).
 *
 * Value references (one block each, in this order; the ModelVariables list has the same order):
 *   [0, NX)                 states x (causality output)
 *   [VR_DER, VR_DER + NX)   their derivatives
 *   [VR_U, VR_U + NU)       inputs (A_o, omega_p[, p_load])
 *   [VR_Y, VR_Y + NY)       output signals
 *   [VR_P, VR_P + NP)       tunable parameters (model constants, CONSTANT_NAMES)
 *
 * No FMI headers are needed: each wrapper declares its standard's types with the standard's
 * ABI. No Python, no SUNDIALS: the importing tool integrates the model.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(_WIN32)
#define LSP_EXPORT __declspec(dllexport)
#else
#define LSP_EXPORT __attribute__((visibility("default")))
#endif

#ifndef LSP_NUFULL
#define LSP_NUFULL 3 /* the model's inputs u (A_o, omega_p, p_load, then component inputs) */
#endif
#define VR_DER (LSP_NX)
#define VR_U (2 * LSP_NX)
#define VR_Y (VR_U + LSP_NU)
#define VR_P (VR_Y + LSP_NY)
#define VR_END (VR_P + LSP_NP)
#define NROW (LSP_NX + LSP_NY)
#define LSP_OK 0
#define LSP_ERROR 3 /* fmi2Error == fmi3Error */

/* everything an FMU state copy must hold */
typedef struct {
  double time;
  double x[LSP_NX];
  double u[LSP_NUFULL];
  double c[LSP_NC];
  double f[LSP_NX];
  double y[LSP_NY];
  double J[NROW * (LSP_NX + LSP_NU)];
  int f_ok, y_ok, J_ok;
} lsp_data;

enum { MODE_INSTANTIATED, MODE_INIT, MODE_EVENT, MODE_CONT, MODE_TERMINATED };

typedef struct lsp_inst_ {
  lsp_data d;
  void (*emit)(struct lsp_inst_ *, int status, const char *msg); /* the wrapper's logger */
  void *logger;
  void *env;
  char name[128];
  int logging;
  int mode;
} lsp_inst;

static void lsp_log(lsp_inst *m, int status, const char *fmt, ...) {
  char buf[512];
  va_list ap;
  if (!m || !m->emit) return;
  if (status == LSP_OK && !m->logging) return;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  m->emit(m, status, buf);
}

static void lsp_reset(lsp_inst *m) {
  int i;
  memset(&m->d, 0, sizeof m->d);
  for (i = 0; i < LSP_NX; i++) m->d.x[i] = LSP_X0[i];
  for (i = 0; i < LSP_NUFULL; i++) m->d.u[i] = LSP_U0[i];
  for (i = 0; i < LSP_NC; i++) m->d.c[i] = LSP_C0[i];
}

static void lsp_dirty(lsp_inst *m) { m->d.f_ok = m->d.y_ok = m->d.J_ok = 0; }

/* evaluate 0: derivatives, 1: outputs, 2: Jacobian (cached until a set) */
static int lsp_eval(lsp_inst *m, int which) {
  const double *arg[LSP_SZ_ARG];
  double *res[LSP_SZ_RES];
  long long iw[LSP_SZ_IW + 1];
  double w[LSP_SZ_W + 1];
  int i, n, flag;
  int *ok = which == 0 ? &m->d.f_ok : which == 1 ? &m->d.y_ok : &m->d.J_ok;
  double *out = which == 0 ? m->d.f : which == 1 ? m->d.y : m->d.J;
  if (*ok) return 0;
  arg[0] = m->d.x;
  arg[1] = m->d.u;
  arg[2] = m->d.c;
  res[0] = out;
  if (which == 0) {
    n = LSP_NX;
    flag = lsp_f(arg, res, iw, w, 0);
  } else if (which == 1) {
    n = LSP_NY;
    flag = lsp_y(arg, res, iw, w, 0);
  } else {
    n = NROW * (LSP_NX + LSP_NU);
    flag = lsp_jac(arg, res, iw, w, 0);
  }
  if (flag) {
    lsp_log(m, LSP_ERROR, "model evaluation failed (flag %d)", flag);
    return -1;
  }
  for (i = 0; i < n; i++) {
    if (!isfinite(out[i])) {
      lsp_log(m, LSP_ERROR, "model evaluation gave NaN/inf at t = %g (entry %d)", m->d.time, i);
      return -1;
    }
  }
  *ok = 1;
  return 0;
}

static lsp_inst *lsp_new(const char *name, int logging) {
  lsp_inst *m = (lsp_inst *)calloc(1, sizeof(lsp_inst));
  if (!m) return NULL;
  snprintf(m->name, sizeof m->name, "%s", name ? name : LSP_MODEL_ID);
  m->logging = logging;
  lsp_reset(m);
  m->mode = MODE_INSTANTIATED;
  return m;
}

static int lsp_get(lsp_inst *m, unsigned int r, double *value) {
  if (r < VR_DER) *value = m->d.x[r];
  else if (r < VR_U) {
    if (lsp_eval(m, 0)) return -1;
    *value = m->d.f[r - VR_DER];
  } else if (r < VR_Y) *value = m->d.u[LSP_UIDX[r - VR_U]];
  else if (r < VR_P) {
    if (lsp_eval(m, 1)) return -1;
    *value = m->d.y[r - VR_Y];
  } else if (r < VR_END) *value = m->d.c[LSP_PIDX[r - VR_P]];
  else {
    lsp_log(m, LSP_ERROR, "get: unknown value reference %u", r);
    return -1;
  }
  return 0;
}

static int lsp_set(lsp_inst *m, unsigned int r, double value) {
  if (r < VR_DER) m->d.x[r] = value;
  else if (r >= VR_U && r < VR_Y) m->d.u[LSP_UIDX[r - VR_U]] = value;
  else if (r >= VR_P && r < VR_END) m->d.c[LSP_PIDX[r - VR_P]] = value;
  else {
    lsp_log(m, LSP_ERROR, "set: value reference %u cannot be set", r);
    return -1;
  }
  lsp_dirty(m);
  return 0;
}

/* d(unknowns)/d(knowns) . seed from the exact Jacobian; unknowns: states (as outputs),
 * derivatives, output signals; knowns: states and inputs */
static int lsp_directional(lsp_inst *m, const unsigned int *unknowns, size_t nu,
                           const unsigned int *knowns, size_t nk, const double *seed,
                           double *out) {
  size_t i, j;
  if (lsp_eval(m, 2)) return -1;
  for (j = 0; j < nk; j++) {
    unsigned int k = knowns[j];
    if (!(k < VR_DER || (k >= VR_U && k < VR_Y))) {
      lsp_log(m, LSP_ERROR, "directional derivative: known %u is not a state or input", k);
      return -1;
    }
  }
  for (i = 0; i < nu; i++) {
    unsigned int r = unknowns[i];
    double s = 0.0;
    int row;
    if (r < VR_DER) { /* a state as an output: the identity */
      for (j = 0; j < nk; j++)
        if (knowns[j] == r) s += seed[j];
      out[i] = s;
      continue;
    }
    if (r >= VR_DER && r < VR_U) row = (int)(r - VR_DER);
    else if (r >= VR_Y && r < VR_P) row = LSP_NX + (int)(r - VR_Y);
    else {
      lsp_log(m, LSP_ERROR, "directional derivative: unknown %u is not a derivative or an "
              "output", r);
      return -1;
    }
    for (j = 0; j < nk; j++) {
      unsigned int k = knowns[j];
      int col = k < VR_DER ? (int)k : LSP_NX + (int)(k - VR_U);
      s += m->d.J[row + col * NROW] * seed[j];
    }
    out[i] = s;
  }
  return 0;
}

/* FMU state: a copy of lsp_data; serialized with the GUID in front */
static void *lsp_state_get(lsp_inst *m, void *state) {
  lsp_data *s = state ? (lsp_data *)state : (lsp_data *)malloc(sizeof(lsp_data));
  if (s) memcpy(s, &m->d, sizeof(lsp_data));
  return s;
}
#define LSP_SERIAL_SIZE (sizeof(lsp_data) + sizeof(LSP_GUID))
static int lsp_serialize(lsp_inst *m, const void *state, unsigned char *bytes, size_t size) {
  if (!state || size < LSP_SERIAL_SIZE) {
    lsp_log(m, LSP_ERROR, "serialize FMU state: buffer too small");
    return -1;
  }
  memcpy(bytes, LSP_GUID, sizeof(LSP_GUID));
  memcpy(bytes + sizeof(LSP_GUID), state, sizeof(lsp_data));
  return 0;
}
static void *lsp_deserialize(lsp_inst *m, const unsigned char *bytes, size_t size) {
  lsp_data *s;
  if (size != LSP_SERIAL_SIZE || memcmp(bytes, LSP_GUID, sizeof(LSP_GUID))) {
    lsp_log(m, LSP_ERROR, "deserialize FMU state: not a state of this FMU");
    return NULL;
  }
  s = (lsp_data *)malloc(sizeof(lsp_data));
  if (s) memcpy(s, bytes + sizeof(LSP_GUID), sizeof(lsp_data));
  return s;
}
