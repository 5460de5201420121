/* Dense linear algebra shared by lspump's CVODES drivers (cvodes_driver.c, cvodes_flow.c):
   the preconditioner of SPGMR is the exact Newton iteration matrix I - gamma J, factored by LU
   with partial pivoting (column-major, n <= 16), so GMRES converges in one iteration. */

/* LU = I - gamma J, factored in place; 0 on success, 1 if singular (CVODES retries) */
static int lsp_iteration_lu(const double *J, double gamma, int n, double *LU, int *piv) {
  for (int j = 0; j < n; j++) for (int i = 0; i < n; i++)
    LU[i + n * j] = (i == j ? 1.0 : 0.0) - gamma * J[i + n * j];
  for (int k = 0; k < n; k++) { /* LU with partial pivoting, column-major */
    int p = k; double mx = fabs(LU[k + n * k]);
    for (int i = k + 1; i < n; i++) if (fabs(LU[i + n * k]) > mx) { mx = fabs(LU[i + n * k]); p = i; }
    piv[k] = p;
    if (mx == 0.0) return 1;
    if (p != k) for (int j = 0; j < n; j++) { double s = LU[k + n * j]; LU[k + n * j] = LU[p + n * j]; LU[p + n * j] = s; }
    for (int i = k + 1; i < n; i++) {
      double l = LU[i + n * k] /= LU[k + n * k];
      for (int j = k + 1; j < n; j++) LU[i + n * j] -= l * LU[k + n * j];
    }
  }
  return 0;
}

/* z = (LU)^-1 r */
static void lsp_lu_solve(const double *LU, const int *piv, int n, const double *r, double *z) {
  for (int i = 0; i < n; i++) z[i] = r[i];
  for (int k = 0; k < n; k++) { int p = piv[k]; if (p != k) { double s = z[k]; z[k] = z[p]; z[p] = s; } }
  for (int i = 0; i < n; i++) for (int j = 0; j < i; j++) z[i] -= LU[i + n * j] * z[j];
  for (int i = n - 1; i >= 0; i--) { for (int j = i + 1; j < n; j++) z[i] -= LU[i + n * j] * z[j]; z[i] /= LU[i + n * i]; }
}

/* o = J v */
static void lsp_matvec(const double *J, int n, const double *v, double *o) {
  for (int i = 0; i < n; i++) { double s = 0; for (int j = 0; j < n; j++) s += J[i + n * j] * v[j]; o[i] = s; }
}

