// The Fortran BLAS / LAPACK routines retrieval calls directly. faiss links
// the same libraries (OpenBLAS and LAPACK on our machines, scripts/deps.txt);
// the top-level CMakeLists.txt finds them for us too.
#pragma once

extern "C" {

// C = alpha * op(A) * op(B) + beta * C, column-major.
int sgemm_(const char* trans_a, const char* trans_b, const int* m,
           const int* n, const int* k, const float* alpha, const float* a,
           const int* lda, const float* b, const int* ldb, const float* beta,
           float* c, const int* ldc);

// C = alpha * op(A) * op(A)^T + beta * C for symmetric C, column-major.
int ssyrk_(const char* uplo, const char* trans, const int* n, const int* k,
           const float* alpha, const float* a, const int* lda,
           const float* beta, float* c, const int* ldc);

// Selected eigenvalues and eigenvectors of a symmetric matrix (MRRR).
int dsyevr_(const char* jobz, const char* range, const char* uplo,
            const int* n, double* a, const int* lda, const double* vl,
            const double* vu, const int* il, const int* iu,
            const double* abstol, int* m, double* w, double* z,
            const int* ldz, int* isuppz, double* work, const int* lwork,
            int* iwork, const int* liwork, int* info);

}  // extern "C"
