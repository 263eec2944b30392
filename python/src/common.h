#pragma once
// Shared by the binding files: NumPy <-> Eigen conversions that check what
// they are given (shape, dtype, finiteness) and name it in the error, and
// options structs built from keyword arguments.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Dense>
#include <exception>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "taskgeo/core/schema.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/maxent.h"

namespace taskgeo::python {

namespace py = pybind11;

// A C-ordered float64 array (converted from any number-like input), its
// dimensions checked: expected_shape entries of -1 match any length. Throws
// ValueError naming `what`, the shape wanted and the shape given, or the
// first non-finite entry when finite is set.
using CArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
CArray CheckedArray(const py::handle& object, const std::string& what, const std::vector<py::ssize_t>& expected_shape,
                    bool finite = true);

// A 1-D vector (size -1: any) or a 2-D matrix, checked as above.
Eigen::VectorXd ToVector(const py::handle& object, const std::string& what, py::ssize_t size = -1);
Eigen::MatrixXd ToMatrix(const py::handle& object, const std::string& what, py::ssize_t rows = -1,
                         py::ssize_t cols = -1);

// C-ordered copies with a given shape (the product must match the size).
py::array_t<double> FromVector(const Eigen::VectorXd& v, std::vector<py::ssize_t> shape = {});
py::array_t<double> FromMatrix(const Eigen::MatrixXd& m);
// A list of L x L matrices as one (n, L, L) array.
py::array_t<double> FromMatrices(const std::vector<Eigen::MatrixXd>& ms);

// Sets each keyword of `keywords` that names an attribute of `options` and
// removes it from the dict; what is left is some other function's (or a mistake).
void ApplyKeywords(py::object options, py::dict& keywords);
// ApplyKeywords for MaxEnt options, where the MaxEnt method is spelled
// maxent_method (method is the friction's or the solver's).
void ApplyMaxEntKeywords(mdp::MaxEntOptions* options, py::dict& keywords);
// Throws TypeError naming the first keyword left over.
void RejectLeftover(const py::dict& keywords, const std::string& function);

// "Name(field=value, ...)" over the properties of an options object, in
// the order they were bound.
std::string OptionsRepr(const py::object& self, const std::string& name);

// Options(**keywords): the defaults of T with the keywords set, unknown
// names rejected.
template <class T, class... Extra>
void DefKeywordInit(py::class_<T, Extra...>& cls) {
  const std::string name = py::str(cls.attr("__name__"));
  cls.def(py::init([name](const py::kwargs& kwargs) {
            T options;
            py::dict keywords(kwargs);
            ApplyKeywords(py::cast(&options, py::return_value_policy::reference), keywords);
            RejectLeftover(keywords, name);
            return options;
          }),
          ("Defaults documented in the C++ header, overridden by keyword: " + name + "(name=value, ...)").c_str());
  cls.def("__repr__", [name](const py::object& self) { return OptionsRepr(self, name); });
}

// While one is alive, SIGINT also sets taskgeo's interrupt flag
// (core/interrupt.h) before Python's own handler runs, so a long call with
// the GIL released ends at its next metric evaluation or MaxEnt solve. Made
// and destroyed with the GIL held; nested and concurrent calls share one
// installation. Nothing is installed where SIGINT is not Python's handler
// (SIG_DFL or SIG_IGN stay as they are).
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;
  // KeyboardInterrupt (Python's handler's own exception, if it raised one)
  // when SIGINT arrived during the call.
  static void RaiseIfInterrupted();
};

// f() with the GIL released and Ctrl-C honoured: KeyboardInterrupt if a
// SIGINT arrived while it ran, whatever f did with it; else f's result or
// exception.
template <typename F>
auto Interruptible(F&& f) -> decltype(f()) {
  std::optional<decltype(f())> result;
  std::exception_ptr failure;
  {
    InterruptScope scope;
    py::gil_scoped_release release;
    try {
      result.emplace(f());
    } catch (...) {
      failure = std::current_exception();
    }
  }
  InterruptScope::RaiseIfInterrupted();
  if (failure) std::rethrow_exception(failure);
  return std::move(*result);
}

// A property per field of T's schema (core/schema.h), documented by the
// field's description: enums read and take their spellings, nested structs
// are left to their own class.
template <class T, class... Extra>
void DefSchemaProperties(py::class_<T, Extra...>& cls) {
  ForEachField<T>([&](const auto& f) {
    using V = typename std::decay_t<decltype(f)>::Type;
    const auto member = f.member;
    if constexpr (HasSpellings<V>::value) {
      cls.def_property(
          f.key, [member](const T& o) { return ToString(o.*member); },
          [member](T& o, const std::string& s) { o.*member = FromString<V>(s); },
          (std::string(f.doc) + ": " + Names<V>()).c_str());
    } else if constexpr (!HasSchema<V>::value) {
      cls.def_readwrite(f.key, member, f.doc);
    }
  });
}

// The C++ field behind a taskgeo.MetricField (bind_geometry.cpp).
const geometry::MetricField& FieldOf(const py::handle& field);

// A Python binding per layer (one file each).
void BindMdp(py::module_& m);
void BindGeometry(py::module_& m);
void BindSolvers(py::module_& m);
void BindCurricula(py::module_& m);
void BindRl(py::module_& m);

}  // namespace taskgeo::python
