/* The FMU runtime's step propagator on a given matrix, as cm_do_step runs it: the series
 * phi_series (cosim_core.c), and the matrix phi_pade times the vector when the series declines.
 * Compiled by tests/lumped/test_fmu_propagator_series.py with an FMU's sources (cosim_core.c is
 * included, for its static functions; n = that model's CM_NX).
 *
 * stdin: h, then A (n x n, column-major), then f (n), then the scales up (n: powers of 2, the
 * diagonal D; down = 1 / up), as C floating-point numbers (hexadecimal for exactness).
 * stdout: "series" or "matrix" (the path taken) or "error", then dx = h phi1(h A) f (n numbers,
 * %a). */
#include "cosim_core.c"

int main(void) {
  static double a[CM_NX * CM_NX + 1], f[CM_NX + 1], up[CM_NX + 1], down[CM_NX + 1];
  static double dx[CM_NX + 1], phi[CM_NX * CM_NX + 1], w[CM_NW * CM_NX * CM_NX + 1];
  int piv[CM_NX + 1];
  double h;
  int i, j, rc;
  if (scanf("%lf", &h) != 1) return 2;
  for (i = 0; i < CM_NX * CM_NX; i++)
    if (scanf("%lf", &a[i]) != 1) return 2;
  for (i = 0; i < CM_NX; i++)
    if (scanf("%lf", &f[i]) != 1) return 2;
  for (i = 0; i < CM_NX; i++) {
    if (scanf("%lf", &up[i]) != 1) return 2;
    down[i] = 1.0 / up[i];
  }
  rc = phi_series(h, a, f, up, down, dx, w);
  if (rc == 1) {
    if (phi_pade(h, a, phi, w, piv) != 0) {
      printf("error\n");
      return 0;
    }
    for (i = 0; i < CM_NX; i++) {
      double s = 0.0;
      for (j = 0; j < CM_NX; j++) s += phi[i + j * CM_NX] * f[j];
      dx[i] = s;
    }
  }
  printf("%s\n", rc == 0 ? "series" : rc == 1 ? "matrix" : "error");
  if (rc >= 0)
    for (i = 0; i < CM_NX; i++) printf("%a\n", dx[i]);
  return 0;
}
