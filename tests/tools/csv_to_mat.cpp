// Test helper: writes a log CSV's columns as the variables of a MAT-file (v5 or v7.3), through
// libmatio, so that the tools can be run on the same log in both formats.
// usage: csv_to_mat IN.csv OUT.mat v5|v73
#include <matio.h>

#include <cstdio>
#include <string>

#include "loopsmith/io/log_csv.hpp"

int main(int argc, char** argv) {
  if (argc != 4) return std::fprintf(stderr, "usage: csv_to_mat IN.csv OUT.mat v5|v73\n"), 2;
  const auto t = loopsmith::io::read_log_csv(argv[1]);
  const std::string v = argv[3];
  mat_t* mat = Mat_CreateVer(argv[2], nullptr, v == "v73" ? MAT_FT_MAT73 : MAT_FT_MAT5);
  if (!mat) return std::fprintf(stderr, "csv_to_mat: cannot create %s\n", argv[2]), 1;
  for (std::size_t i = 0; i < t.names.size(); ++i) {
    std::size_t dims[2] = {t.columns[i].size(), 1};
    matvar_t* var = Mat_VarCreate(t.names[i].c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                  const_cast<double*>(t.columns[i].data()), MAT_F_DONT_COPY_DATA);
    if (!var || Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) != 0) return std::fprintf(stderr, "csv_to_mat: write failed\n"), 1;
    Mat_VarFree(var);
  }
  Mat_Close(mat);
  return 0;
}
