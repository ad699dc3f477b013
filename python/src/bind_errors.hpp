// How the bindings turn the core's status values into Python exceptions.
#pragma once

#include <pybind11/pybind11.h>

#include <cstddef>
#include <string>

#include <skyreach/status.hpp>

namespace skyreach_py {

namespace py = pybind11;

// A refusal (ConfigStatus, SnapshotStatus) becomes ValueError("<field>: <message>"), the field as
// the core named it (status.hpp's with_field_prefix is the one rule that nests names); `context`,
// if given, leads ("restore(): <field>: ...").
template <typename Code, std::size_t MessageSize>
void raise_if_error(const skyreach::BasicStatus<Code, MessageSize>& s, const char* context = nullptr) {
  if (s.ok()) return;
  std::string text = context != nullptr ? std::string(context) + ": " : std::string();
  throw py::value_error(text + s.field + ": " + s.message);
}

}  // namespace skyreach_py
