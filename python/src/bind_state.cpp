// Python bindings of snapshots and warm start (snapshot.hpp, config_fields.hpp): Controller and
// ModelReferenceController gain snapshot() / restore() (the whole state as bytes) and
// config_fingerprint(); the module gains config_fingerprint(config) and config_field_names().
// The files (python/skyreach/state_files.py) are built on these.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <skyreach/config_fields.hpp>
#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>
#include <skyreach/snapshot.hpp>

#include "bind_common.hpp"

namespace py = pybind11;
using namespace skyreach;

namespace {

// The bindings' controllers are Dynamic-size doubles of any size: a snapshot of this capacity holds
// 64 DOF (the controllers' limit) with full M, C, K, friction and 256 actuators (~117 KB; made on
// the heap per call).
constexpr int kMaxDofs = 64;
constexpr std::size_t kCapacity =
    snapshot_state_bytes<double>(SnapshotLaw::ModelReference, kMaxDofs, 256, 3 * kMaxDofs * kMaxDofs + kMaxDofs);
using PySnapshot = Snapshot<double, Dynamic, Dynamic, Dynamic, kCapacity>;

py::dict fingerprint_dict(const ConfigFingerprint& f, SnapshotLaw law) {
  py::dict out;
  char name[80];
  for (int i = 0; i < f.field_count; ++i) {
    config_field_name(law, i, name, sizeof name);
    out[py::str(name)] = py::int_(f.field[i]);
  }
  return out;
}

// The bytes of a snapshot from any buffer of bytes (bytes, bytearray, memoryview, a numpy uint8
// array), checked for length, into a Snapshot object.
std::unique_ptr<PySnapshot> snapshot_from(const py::buffer& data) {
  const py::buffer_info info = data.request();
  if (info.itemsize != 1 || info.ndim != 1 || (info.ndim == 1 && info.strides[0] != 1))
    throw py::value_error("restore(): expected the bytes of a snapshot (bytes, bytearray or a contiguous 1-D uint8 "
                          "array), got a buffer of " +
                          std::to_string(info.ndim) + " dimension(s) and items of " + std::to_string(info.itemsize) +
                          " bytes");
  const std::size_t n = static_cast<std::size_t>(info.size);
  if (n < PySnapshot::header_bytes)
    throw py::value_error("restore(): " + std::to_string(n) + " bytes is shorter than a snapshot's header (" +
                          std::to_string(PySnapshot::header_bytes) + " bytes): not a snapshot, or truncated");
  if (n > sizeof(PySnapshot))
    throw py::value_error("restore(): " + std::to_string(n) + " bytes is longer than any snapshot (" +
                          std::to_string(sizeof(PySnapshot)) + " bytes)");
  auto s = std::make_unique<PySnapshot>();
  std::memcpy(static_cast<void*>(s.get()), info.ptr, n);
  if (s->header.magic == snapshot_magic && s->header.format_version == snapshot_format_version && s->size() != n)
    throw py::value_error("restore(): the snapshot's header says " + std::to_string(s->size()) + " bytes, got " +
                          std::to_string(n) + (n < s->size() ? ": truncated" : ": trailing bytes"));
  return s;
}

template <typename Ctl>
void def_state(py::module_& m, const char* name) {
  auto cls = py::reinterpret_borrow<py::class_<Ctl>>(m.attr(name));
  cls.def(
         "snapshot",
         [](const Ctl& c) {
           auto s = std::make_unique<PySnapshot>();
           const SnapshotStatus r = c.snapshot(*s);
           skyreach_py::raise_if_error(r, "snapshot()");
           return py::bytes(reinterpret_cast<const char*>(s.get()), s->size());
         },
         "The whole state (filters, manifold or reference model, a-hat, fault detectors, engagement, counters) "
         "with the configuration's fingerprint, as bytes (snapshot.hpp). restore() on a controller of the same "
         "configuration continues bit for bit.")
      .def(
          "restore",
          [](Ctl& c, const py::buffer& data) {
            const std::unique_ptr<PySnapshot> s = snapshot_from(data);
            const SnapshotStatus r = c.restore(*s);
            skyreach_py::raise_if_error(r, "restore()");
          },
          py::arg("snapshot"),
          "Puts the controller exactly where the snapshot's was. ValueError naming what differs (a configuration "
          "field, the law, the sizes, the format version) or what is wrong (corrupt, truncated); the controller "
          "is then unchanged.")
      .def(
          "set_estimates", [](Ctl& c, const Eigen::VectorXd& a) { skyreach_py::raise_if_error(c.set_estimates(a)); },
          py::arg("estimates"),
          "Sets a-hat (a warm start): p finite entries, inside the projection set if one is configured; "
          "ValueError otherwise, a-hat unchanged. Set while disengaged, the next engage() is bumpless.")
      .def(
          "config_fingerprint",
          [](const Ctl& c) {
            return fingerprint_dict(c.config_fingerprint(), std::is_same<Ctl, DynamicController>::value
                                                                ? SnapshotLaw::ModelReaching
                                                                : SnapshotLaw::ModelReference);
          },
          "One hash per configuration field ({field: int}) of the configuration this controller was built with.");
}

}  // namespace

void bind_state(py::module_& m) {
  def_state<DynamicController>(m, "Controller");
  def_state<DynamicModelReferenceController>(m, "ModelReferenceController");
  m.def(
      "config_fingerprint",
      [](const DynamicConfig& c) {
        return fingerprint_dict(controller_config_fingerprint(c), SnapshotLaw::ModelReaching);
      },
      py::arg("config"),
      "One hash per field ({field: int}) of a ControllerConfig, as Controller.config_fingerprint().");
  m.def(
      "config_fingerprint",
      [](const DynamicModelReferenceConfig& c) {
        return fingerprint_dict(model_reference_config_fingerprint(c), SnapshotLaw::ModelReference);
      },
      py::arg("config"),
      "One hash per field ({field: int}, 'law.<field>' for the shared settings) of a ModelReferenceConfig.");
  m.def(
      "config_field_names",
      []() {
        return std::vector<std::string>(std::begin(controller_config_fields), std::end(controller_config_fields));
      },
      "The ControllerConfig fields a fingerprint hashes, in order (the one list, config_fields.hpp).");
  m.attr("snapshot_format_version") = py::int_(snapshot_format_version);
}
