#include "common.h"

#include <cmath>
#include <csignal>
#include <mutex>
#include <sstream>

#include "taskgeo/core/interrupt.h"

namespace taskgeo::python {

namespace {

// The installation InterruptScope shares: how many scopes are alive, and
// the handler to chain to and restore.
std::mutex interrupt_mutex;
int interrupt_scopes = 0;
bool interrupt_installed = false;
struct sigaction python_sigint;

void OnSigint(int signal) {
  RequestInterrupt();
  if (python_sigint.sa_handler != SIG_DFL && python_sigint.sa_handler != SIG_IGN) python_sigint.sa_handler(signal);
}

}  // namespace

InterruptScope::InterruptScope() {
  const std::lock_guard<std::mutex> lock(interrupt_mutex);
  if (interrupt_scopes++ > 0) return;
  ClearInterrupt();
  struct sigaction current;
  if (::sigaction(SIGINT, nullptr, &current) != 0 || (current.sa_flags & SA_SIGINFO) || current.sa_handler == SIG_DFL ||
      current.sa_handler == SIG_IGN)
    return;
  python_sigint = current;
  struct sigaction ours = current;
  ours.sa_handler = OnSigint;
  interrupt_installed = ::sigaction(SIGINT, &ours, nullptr) == 0;
}

InterruptScope::~InterruptScope() {
  const std::lock_guard<std::mutex> lock(interrupt_mutex);
  if (--interrupt_scopes > 0 || !interrupt_installed) return;
  ::sigaction(SIGINT, &python_sigint, nullptr);
  interrupt_installed = false;
}

void InterruptScope::RaiseIfInterrupted() {
  {
    const std::lock_guard<std::mutex> lock(interrupt_mutex);
    if (!InterruptRequested()) return;
    if (interrupt_scopes == 0) ClearInterrupt();
  }
  // Python's handler was tripped by OnSigint: running it raises its
  // KeyboardInterrupt (or whatever a user's handler raises).
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

namespace {
std::string ShapeText(const std::vector<py::ssize_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s << ", ";
    if (shape[i] < 0)
      s << "n";
    else
      s << shape[i];
  }
  if (shape.size() == 1) s << ",";
  s << ")";
  return s.str();
}
}  // namespace

CArray CheckedArray(const py::handle& object, const std::string& what, const std::vector<py::ssize_t>& expected_shape,
                    bool finite) {
  // NumPy would cast complex numbers to their real part with only a warning.
  if (py::module_::import("numpy").attr("iscomplexobj")(object).cast<bool>())
    throw py::value_error(what + ": complex numbers are not accepted");
  CArray a;
  try {
    a = CArray::ensure(object);
  } catch (const py::error_already_set&) {
  }
  if (!a)
    throw py::value_error(what + ": expected an array of numbers, got " + std::string(py::str(object.get_type())));
  std::vector<py::ssize_t> shape(a.shape(), a.shape() + a.ndim());
  bool match = shape.size() == expected_shape.size();
  for (size_t i = 0; match && i < shape.size(); ++i) match = expected_shape[i] < 0 || expected_shape[i] == shape[i];
  if (!match)
    throw py::value_error(what + ": expected shape " + ShapeText(expected_shape) + ", got " + ShapeText(shape));
  if (finite) {
    const double* d = a.data();
    for (py::ssize_t i = 0; i < a.size(); ++i)
      if (!std::isfinite(d[i])) {
        std::ostringstream s;
        s << what << ": entry " << i << " (flat index) is " << d[i] << ", not finite";
        throw py::value_error(s.str());
      }
  }
  return a;
}

Eigen::VectorXd ToVector(const py::handle& object, const std::string& what, py::ssize_t size) {
  const auto a = CheckedArray(object, what, {size});
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

Eigen::MatrixXd ToMatrix(const py::handle& object, const std::string& what, py::ssize_t rows, py::ssize_t cols) {
  const auto a = CheckedArray(object, what, {rows, cols});
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(a.data(), a.shape(0),
                                                                                                  a.shape(1));
}

py::array_t<double> FromVector(const Eigen::VectorXd& v, std::vector<py::ssize_t> shape) {
  if (shape.empty()) shape = {v.size()};
  py::array_t<double> a(shape);
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::array_t<double> FromMatrix(const Eigen::MatrixXd& m) {
  py::array_t<double> a({m.rows(), m.cols()});
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(a.mutable_data(), m.rows(),
                                                                                     m.cols()) = m;
  return a;
}

py::array_t<double> FromMatrices(const std::vector<Eigen::MatrixXd>& ms) {
  const py::ssize_t rows = ms.empty() ? 0 : ms[0].rows(), cols = ms.empty() ? 0 : ms[0].cols();
  py::array_t<double> a({static_cast<py::ssize_t>(ms.size()), rows, cols});
  for (size_t k = 0; k < ms.size(); ++k)
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        a.mutable_data() + k * rows * cols, rows, cols) = ms[k];
  return a;
}

void ApplyKeywords(py::object options, py::dict& keywords) {
  if (!options) throw py::error_already_set();  // a type without a binding
  std::vector<std::string> used;
  for (auto item : keywords) {
    const std::string key = py::str(item.first);
    if (key.rfind("__", 0) == 0 || !py::hasattr(options, key.c_str())) continue;
    options.attr(key.c_str()) = item.second;
    used.push_back(key);
  }
  for (const std::string& key : used) PyDict_DelItemString(keywords.ptr(), key.c_str());
}

void ApplyMaxEntKeywords(mdp::MaxEntOptions* options, py::dict& keywords) {
  if (keywords.contains("maxent_method")) {
    options->method = FromString<mdp::MaxEntMethod>(py::str(keywords["maxent_method"]));
    PyDict_DelItemString(keywords.ptr(), "maxent_method");
  }
  ApplyKeywords(py::cast(options, py::return_value_policy::reference), keywords);
}

std::string OptionsRepr(const py::object& self, const std::string& name) {
  const py::object property = py::module_::import("builtins").attr("property");
  std::string out = name + "(";
  bool first = true;
  for (auto item : py::dict(self.get_type().attr("__dict__"))) {
    if (!py::isinstance(item.second, property)) continue;
    const std::string key = py::str(item.first);
    out += (first ? "" : ", ") + key + "=" + std::string(py::repr(self.attr(key.c_str())));
    first = false;
  }
  return out + ")";
}

void RejectLeftover(const py::dict& keywords, const std::string& function) {
  for (auto item : keywords)
    throw py::type_error(function + "() got an unexpected keyword argument '" + std::string(py::str(item.first)) + "'");
}

}  // namespace taskgeo::python
