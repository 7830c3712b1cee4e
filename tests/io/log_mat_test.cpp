// Logs from MAT-files: the test writes v5 and v7.3 files through libmatio itself, reads them back
// as log tables, and fits a bundled log from its CSV and from the same columns in a MAT-file.
#include "loopsmith/io/log_mat.hpp"

#include <matio.h>

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("loopsmith_mat_" + std::to_string(::getpid()) + "_" + name)).string();
}

// One MAT-file writer: variables added by name, as column vectors (or N x M matrices).
class Writer {
 public:
  Writer(const std::string& path, mat_ft version) : mat_(Mat_CreateVer(path.c_str(), nullptr, version)) {
    REQUIRE(mat_ != nullptr);
  }
  ~Writer() { Mat_Close(mat_); }
  void matrix(const std::string& name, std::vector<double> data, std::size_t rows, std::size_t cols) {
    std::size_t dims[2] = {rows, cols};
    matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, data.data(), 0);
    REQUIRE(v != nullptr);
    REQUIRE(Mat_VarWrite(mat_, v, MAT_COMPRESSION_NONE) == 0);
    Mat_VarFree(v);
  }
  void column(const std::string& name, const std::vector<double>& data) { matrix(name, data, data.size(), 1); }
  void text(const std::string& name, const std::string& s) {
    std::size_t dims[2] = {1, s.size()};
    matvar_t* v = Mat_VarCreate(name.c_str(), MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(s.data()), 0);
    REQUIRE(v != nullptr);
    REQUIRE(Mat_VarWrite(mat_, v, MAT_COMPRESSION_NONE) == 0);
    Mat_VarFree(v);
  }
  // A struct s with fields Time (N x 1) and Data (N x 2): a timeseries as it is saved.
  void timeseries(const std::string& name, const std::vector<double>& time, const std::vector<double>& data2) {
    std::size_t sdims[2] = {1, 1};
    const char* fields[] = {"Time", "Data"};
    matvar_t* s = Mat_VarCreateStruct(name.c_str(), 2, sdims, fields, 2);
    REQUIRE(s != nullptr);
    std::size_t tdims[2] = {time.size(), 1}, ddims[2] = {time.size(), 2};
    matvar_t* t = Mat_VarCreate("Time", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, tdims, const_cast<double*>(time.data()), MAT_F_DONT_COPY_DATA);
    matvar_t* d = Mat_VarCreate("Data", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, ddims, const_cast<double*>(data2.data()), MAT_F_DONT_COPY_DATA);
    Mat_VarSetStructFieldByName(s, "Time", 0, t);
    Mat_VarSetStructFieldByName(s, "Data", 0, d);
    REQUIRE(Mat_VarWrite(mat_, s, MAT_COMPRESSION_NONE) == 0);
    Mat_VarFree(s);
  }

 private:
  mat_t* mat_;
};

}  // namespace

TEST_CASE("MAT log: variables, a timeseries struct's fields and a matrix's columns, v5 and v7.3") {
  for (const mat_ft version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    INFO((version == MAT_FT_MAT5 ? "v5" : "v7.3"));
    const std::string path = temp_path("vars.mat");
    const std::vector<double> t{0.0, 0.001, 0.002, 0.003}, u{1.0, -2.5, 1e-300, 3.0}, y{0.1, 0.2, 0.3, 0.4};
    {
      Writer w(path, version);
      w.column("t", t);
      w.matrix("u", u, 1, 4);  // a row vector is a column too
      w.column("y", y);
      w.timeseries("ts", t, {1, 2, 3, 4, 5, 6, 7, 8});
      w.matrix("Ts", {0.001}, 1, 1);
      w.column("par", {1.0, 2.0});
      w.text("note", "bench run");
    }
    REQUIRE(io::is_mat_file(path));
    const auto tab = io::read_log(path);
    std::filesystem::remove(path);
    CHECK(tab.rows() == 4);
    CHECK(tab.get("t", "") == t);
    CHECK(tab.get("u", "") == u);
    CHECK(tab.get("y", "") == y);
    CHECK(tab.get("ts.Time", "") == t);
    CHECK(tab.get("ts.Data:1", "") == std::vector<double>{1, 2, 3, 4});
    CHECK(tab.get("ts.Data:2", "") == std::vector<double>{5, 6, 7, 8});
    try {
      (void)tab.get("r", "");
      FAIL("a missing column was found");
    } catch (const InputError& e) {
      const std::string m = e.what();
      CHECK_THAT(m, Catch::Contains("no column `r`") && Catch::Contains("`Ts` (a scalar)") &&
                        Catch::Contains("`note` (text)") && Catch::Contains("`par` (2 samples, where the log has 4)"));
    }
  }
}

TEST_CASE("MAT log: the same fit as from the CSV of the same data, to 1e-12") {
  const std::string csv = test::data_path("titan2/logs/posture1_stepped.csv");
  const auto table = io::read_log_csv(csv);
  ident::PlantFitJob job;
  const auto from_csv = ident::fit_plant(table, io::read_file(csv, io::kMaxCsvBytes), "p", job);
  REQUIRE(from_csv.fit.converged);
  for (const mat_ft version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    INFO((version == MAT_FT_MAT5 ? "v5" : "v7.3"));
    const std::string path = temp_path("fit.mat");
    {
      Writer w(path, version);
      for (std::size_t i = 0; i < table.names.size(); ++i) w.column(table.names[i], table.columns[i]);
    }
    const auto from_mat = ident::fit_plant(io::read_log(path), "", "p", job);
    std::filesystem::remove(path);
    REQUIRE(from_mat.fit.converged);
    const auto& a = from_csv.fit.tf;
    const auto& b = from_mat.fit.tf;
    REQUIRE(a.den().degree() == b.den().degree());
    for (int k = 0; k <= a.den().degree(); ++k) CHECK(b.den()[k] == Approx(a.den()[k]).epsilon(1e-12));
    for (int k = 0; k <= a.num().degree(); ++k) CHECK(b.num()[k] == Approx(a.num()[k]).epsilon(1e-12));
  }
}

TEST_CASE("MAT log: what cannot be read is an InputError naming the file (and the variable)") {
  const std::string path = temp_path("bad.mat");
  {  // a MAT header over garbage
    std::ofstream f(path, std::ios::binary);
    f << "MATLAB 5.0 MAT-file, Platform: x, Created on: never" << std::string(80, ' ') << "garbage\x01\x02\x03";
  }
  REQUIRE(io::is_mat_file(path));
  CHECK_THROWS_AS(io::read_log(path), InputError);
  {
    Writer w(path, MAT_FT_MAT5);
    w.column("t", {0.0, 1.0, 2.0});
    w.column("y", {0.0, std::nan(""), 1.0});
  }
  try {
    (void)io::read_log(path);
    FAIL("a NaN was read");
  } catch (const InputError& e) {
    CHECK(e.file() == path);
    CHECK_THAT(std::string(e.what()), Catch::Contains("variable `y`") && Catch::Contains("sample 2"));
  }
  {
    Writer w(path, MAT_FT_MAT5);
    w.text("note", "no numbers here");
  }
  CHECK_THROWS_WITH(io::read_log(path), Catch::Contains("no numeric vector or matrix") && Catch::Contains("`note` (text)"));
  std::filesystem::remove(path);
  CHECK_FALSE(io::is_mat_file(test::data_path("titan2/logs/posture1_stepped.csv")));
}
