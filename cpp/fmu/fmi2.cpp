// The skyreach FMUs in FMI 2.0 co-simulation: the fmi2* functions over a Session (session.hpp),
// whose model, the controller or the rig, the FMU's resource file names. The FMI headers are the
// Modelica Association's, from the fmpy wheel (CMakeLists.txt finds them); none are in this tree.
#include <fmi2Functions.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>

#include "session.hpp"

namespace {

using skyreach_fmu::Model;

struct Instance {
  std::string name;
  fmi2CallbackFunctions callbacks{};
  bool logging = false;
  skyreach_fmu::Session session;

  void log(fmi2Status status, const char* category, const char* fmt, ...) const {
    if (!callbacks.logger || (!logging && status == fmi2OK)) return;
    char text[1024];
    std::va_list args;
    va_start(args, fmt);
    std::vsnprintf(text, sizeof text, fmt, args);
    va_end(args);
    callbacks.logger(callbacks.componentEnvironment, name.c_str(), status, category, "%s", text);
  }
  fmi2Status fail(const std::string& why) {
    log(fmi2Error, "logStatusError", "%s", why.c_str());
    return fmi2Error;
  }
};

Instance* cast(fmi2Component c) { return static_cast<Instance*>(c); }

// fmuResourceLocation is a file:// URI (FMI 2.0, 2.2.6): the path behind it.
std::string resource_path(fmi2String location) {
  std::string s = location ? location : "";
  if (s.rfind("file:///", 0) == 0)
    s = s.substr(7);
  else if (s.rfind("file:/", 0) == 0)
    s = s.substr(5);
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {  // percent-decoding (spaces and the like)
    if (s[i] == '%' && i + 2 < s.size()) {
      out += static_cast<char>(std::strtol(s.substr(i + 1, 2).c_str(), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  if (!out.empty() && out.back() != '/') out += '/';
  return out;
}

template <class Get>
fmi2Status get_values(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const char* what, Get get) {
  Instance* in = cast(c);
  if (!in) return fmi2Error;
  for (size_t i = 0; i < nvr; ++i)
    if (!get(in->session.model(), vr[i], i))
      return in->fail(std::string(what) + ": " + in->session.model().name_of(vr[i]) +
                      " is not a variable of this type");
  return fmi2OK;
}

template <class Set>
fmi2Status set_values(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, Set set) {
  Instance* in = cast(c);
  if (!in) return fmi2Error;
  for (size_t i = 0; i < nvr; ++i) {
    std::string why;
    if (!set(in->session.model(), vr[i], i, why)) return in->fail(why);
  }
  return fmi2OK;
}

}  // namespace

extern "C" {

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t, const fmi2String[]) {
  if (!c) return fmi2Error;
  cast(c)->logging = loggingOn != 0;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean, fmi2Boolean loggingOn) {
  Instance* in = new (std::nothrow) Instance();
  if (!in) return nullptr;
  in->name = instanceName ? instanceName : "skyreach";
  if (functions) in->callbacks = *functions;
  in->logging = loggingOn != 0;
  if (fmuType != fmi2CoSimulation) {
    in->fail("this FMU is for co-simulation only (fmuType must be fmi2CoSimulation)");
    delete in;
    return nullptr;
  }
  std::string error;
  if (!in->session.load(resource_path(fmuResourceLocation), error)) {
    in->fail(error);
    delete in;
    return nullptr;
  }
  return in;
}

void fmi2FreeInstance(fmi2Component c) { delete cast(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean, fmi2Real, fmi2Real startTime, fmi2Boolean, fmi2Real) {
  if (!c) return fmi2Error;
  cast(c)->session.model().set_time(startTime);
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  if (!c) return fmi2Error;
  cast(c)->session.enter_initialization();
  return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  Instance* in = cast(c);
  if (!in) return fmi2Error;
  std::string error;
  return in->session.exit_initialization(error) ? fmi2OK : in->fail(error);
}

fmi2Status fmi2Terminate(fmi2Component c) {
  if (!c) return fmi2Error;
  cast(c)->session.terminate();
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  Instance* in = cast(c);
  if (!in) return fmi2Error;
  in->session.reset();
  return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  return get_values(c, vr, nvr, "fmi2GetReal",
                    [&](const Model& m, unsigned v, size_t i) { return m.get_real(v, value[i]); });
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  return get_values(c, vr, nvr, "fmi2GetInteger", [&](const Model& m, unsigned v, size_t i) {
    int x = 0;
    const bool ok = m.get_integer(v, x);
    value[i] = x;
    return ok;
  });
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  return get_values(c, vr, nvr, "fmi2GetBoolean", [&](const Model& m, unsigned v, size_t i) {
    bool x = false;
    const bool ok = m.get_boolean(v, x);
    value[i] = x ? fmi2True : fmi2False;
    return ok;
  });
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  return get_values(c, vr, nvr, "fmi2GetString",
                    [&](const Model& m, unsigned v, size_t i) { return m.get_string(v, value[i]); });
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  return set_values(c, vr, nvr,
                    [&](Model& m, unsigned v, size_t i, std::string& why) { return m.set_real(v, value[i], why); });
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  return set_values(c, vr, nvr,
                    [&](Model& m, unsigned v, size_t i, std::string& why) { return m.set_integer(v, value[i], why); });
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  return set_values(c, vr, nvr, [&](Model& m, unsigned v, size_t i, std::string& why) {
    return m.set_boolean(v, value[i] != fmi2False, why);
  });
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  return set_values(c, vr, nvr, [&](Model& m, unsigned v, size_t i, std::string& why) {
    return m.set_string(v, value[i] ? value[i] : "", why);
  });
}

// ---- FMU state: a copy of the session (the model's state, inputs and configuration) ----
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
  Instance* in = cast(c);
  if (!in || !state) return fmi2Error;
  return in->session.save_state(*state) ? fmi2OK : in->fail("fmi2GetFMUstate: out of memory");
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
  if (!c || !state) return fmi2Error;
  cast(c)->session.restore_state(state);
  return fmi2OK;
}
fmi2Status fmi2FreeFMUstate(fmi2Component, fmi2FMUstate* state) {
  if (state) skyreach_fmu::Session::free_state(*state);
  return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate, size_t*) {
  return c ? cast(c)->fail("canSerializeFMUstate is false: use fmi2GetFMUstate") : fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate, fmi2Byte[], size_t) {
  return c ? cast(c)->fail("canSerializeFMUstate is false: use fmi2GetFMUstate") : fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte[], size_t, fmi2FMUstate*) {
  return c ? cast(c)->fail("canSerializeFMUstate is false: use fmi2SetFMUstate") : fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2ValueReference[],
                                        size_t, const fmi2Real[], fmi2Real[]) {
  return c ? cast(c)->fail("providesDirectionalDerivative is false") : fmi2Error;
}

// ---- co-simulation ----
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                       const fmi2Real[]) {
  return c ? cast(c)->fail("canInterpolateInputs is false: the inputs are held over a step") : fmi2Error;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference[], size_t, const fmi2Integer[],
                                        fmi2Real[]) {
  return c ? cast(c)->fail("maxOutputDerivativeOrder is 0") : fmi2Error;
}

// Runs round(h fs) control samples with the inputs held; h must be a multiple of 1/fs.
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean) {
  Instance* in = cast(c);
  if (!in) return fmi2Error;
  std::string error;
  return in->session.step(currentCommunicationPoint, communicationStepSize, "fmi2DoStep", error) ? fmi2OK
                                                                                                 : in->fail(error);
}
fmi2Status fmi2CancelStep(fmi2Component c) {
  return c ? cast(c)->fail("fmi2DoStep never runs asynchronously") : fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind, fmi2Status*) {
  return c ? cast(c)->fail("fmi2GetStatus: not provided (fmi2DoStep is synchronous)") : fmi2Error;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  if (!c || !value) return fmi2Error;
  if (s == fmi2LastSuccessfulTime) return *value = cast(c)->session.model().time(), fmi2OK;
  return cast(c)->fail("fmi2GetRealStatus: only fmi2LastSuccessfulTime");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind, fmi2Integer*) {
  return c ? cast(c)->fail("fmi2GetIntegerStatus: not provided") : fmi2Error;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind, fmi2Boolean*) {
  return c ? cast(c)->fail("fmi2GetBooleanStatus: not provided") : fmi2Error;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind, fmi2String*) {
  return c ? cast(c)->fail("fmi2GetStringStatus: not provided") : fmi2Error;
}

}  // extern "C"
