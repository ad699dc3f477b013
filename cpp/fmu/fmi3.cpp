// The skyreach FMUs in FMI 3.0 co-simulation: the fmi3* functions over a Session (session.hpp), the
// same variables and value references as the FMI 2.0 ones (fmi2.cpp), every variable a scalar.
// Co-simulation without event mode: after initialization the FMU is in step mode. The FMI headers
// are the Modelica Association's, from the fmpy wheel (CMakeLists.txt).
#include <fmi3Functions.h>

#include <cstdarg>
#include <cstdio>
#include <new>
#include <string>

#include "session.hpp"

namespace {

using skyreach_fmu::Model;

struct Instance {
  std::string name;
  fmi3InstanceEnvironment environment = nullptr;
  fmi3LogMessageCallback logger = nullptr;
  bool logging = false;
  skyreach_fmu::Session session;

  fmi3Status fail(const std::string& why) const {
    if (logger) logger(environment, fmi3Error, "logStatusError", why.c_str());
    return fmi3Error;
  }
};

Instance* cast(fmi3Instance c) { return static_cast<Instance*>(c); }

fmi3Status unsupported(fmi3Instance c, const char* function) {
  return c ? cast(c)->fail(std::string(function) + ": not supported by this FMU (co-simulation, step mode only)")
           : fmi3Error;
}

template <class Get>
fmi3Status get_values(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t nValues, const char* what,
                      Get get) {
  Instance* in = cast(c);
  if (!in) return fmi3Error;
  if (nValues != nvr) return in->fail(std::string(what) + ": every variable of this FMU is a scalar (nValues = nvr)");
  for (size_t i = 0; i < nvr; ++i)
    if (!get(in->session.model(), vr[i], i))
      return in->fail(std::string(what) + ": " + in->session.model().name_of(vr[i]) +
                      " is not a variable of this type");
  return fmi3OK;
}

template <class Set>
fmi3Status set_values(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t nValues, const char* what,
                      Set set) {
  Instance* in = cast(c);
  if (!in) return fmi3Error;
  if (nValues != nvr) return in->fail(std::string(what) + ": every variable of this FMU is a scalar (nValues = nvr)");
  for (size_t i = 0; i < nvr; ++i) {
    std::string why;
    if (!set(in->session.model(), vr[i], i, why)) return in->fail(why);
  }
  return fmi3OK;
}

}  // namespace

extern "C" {

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t, const fmi3String[]) {
  if (!c) return fmi3Error;
  cast(c)->logging = loggingOn;
  return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
                                          fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger) {
  if (logger) logger(environment, fmi3Error, "logStatusError", "this FMU is for co-simulation only");
  return nullptr;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
                                               fmi3InstanceEnvironment environment, fmi3LogMessageCallback logger,
                                               fmi3ClockUpdateCallback, fmi3LockPreemptionCallback,
                                               fmi3UnlockPreemptionCallback) {
  if (logger) logger(environment, fmi3Error, "logStatusError", "this FMU is for co-simulation only");
  return nullptr;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String, fmi3String resourcePath, fmi3Boolean,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean,
                                         const fmi3ValueReference[], size_t, fmi3InstanceEnvironment environment,
                                         fmi3LogMessageCallback logger, fmi3IntermediateUpdateCallback) {
  Instance* in = new (std::nothrow) Instance();
  if (!in) return nullptr;
  in->name = instanceName ? instanceName : "skyreach";
  in->environment = environment;
  in->logger = logger;
  in->logging = loggingOn;
  if (eventModeUsed) {
    in->fail("eventModeUsed: this FMU has no events (hasEventMode is false)");
    delete in;
    return nullptr;
  }
  std::string path = resourcePath ? resourcePath : "";  // FMI 3.0: a path, ending in a separator
  if (!path.empty() && path.back() != '/') path += '/';
  std::string error;
  if (!in->session.load(path, error)) {
    in->fail(error);
    delete in;
    return nullptr;
  }
  return in;
}

void fmi3FreeInstance(fmi3Instance c) { delete cast(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean, fmi3Float64, fmi3Float64 startTime, fmi3Boolean,
                                       fmi3Float64) {
  if (!c) return fmi3Error;
  cast(c)->session.enter_initialization();
  cast(c)->session.model().set_time(startTime);
  return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
  Instance* in = cast(c);
  if (!in) return fmi3Error;
  std::string error;
  return in->session.exit_initialization(error) ? fmi3OK : in->fail(error);
}

fmi3Status fmi3EnterStepMode(fmi3Instance c) { return c ? fmi3OK : fmi3Error; }

fmi3Status fmi3Terminate(fmi3Instance c) {
  if (!c) return fmi3Error;
  cast(c)->session.terminate();
  return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c) {
  Instance* in = cast(c);
  if (!in) return fmi3Error;
  in->session.reset();
  return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
  return get_values(c, vr, nvr, nValues, "fmi3GetFloat64",
                    [&](const Model& m, unsigned v, size_t i) { return m.get_real(v, values[i]); });
}
fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
  return get_values(c, vr, nvr, nValues, "fmi3GetInt32", [&](const Model& m, unsigned v, size_t i) {
    int x = 0;
    const bool ok = m.get_integer(v, x);
    values[i] = x;
    return ok;
  });
}
fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues) {
  return get_values(c, vr, nvr, nValues, "fmi3GetBoolean", [&](const Model& m, unsigned v, size_t i) {
    bool x = false;
    const bool ok = m.get_boolean(v, x);
    values[i] = x;
    return ok;
  });
}
fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues) {
  return get_values(c, vr, nvr, nValues, "fmi3GetString",
                    [&](const Model& m, unsigned v, size_t i) { return m.get_string(v, values[i]); });
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
  return set_values(c, vr, nvr, nValues, "fmi3SetFloat64",
                    [&](Model& m, unsigned v, size_t i, std::string& why) { return m.set_real(v, values[i], why); });
}
fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues) {
  return set_values(c, vr, nvr, nValues, "fmi3SetInt32",
                    [&](Model& m, unsigned v, size_t i, std::string& why) { return m.set_integer(v, values[i], why); });
}
fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues) {
  return set_values(c, vr, nvr, nValues, "fmi3SetBoolean",
                    [&](Model& m, unsigned v, size_t i, std::string& why) { return m.set_boolean(v, values[i], why); });
}
fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues) {
  return set_values(c, vr, nvr, nValues, "fmi3SetString", [&](Model& m, unsigned v, size_t i, std::string& why) {
    return m.set_string(v, values[i] ? values[i] : "", why);
  });
}

// ---- FMU state: a copy of the session (the model's state, inputs and configuration) ----
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* state) {
  Instance* in = cast(c);
  if (!in || !state) return fmi3Error;
  return in->session.save_state(*state) ? fmi3OK : in->fail("fmi3GetFMUState: out of memory");
}
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState state) {
  if (!c || !state) return fmi3Error;
  cast(c)->session.restore_state(state);
  return fmi3OK;
}
fmi3Status fmi3FreeFMUState(fmi3Instance, fmi3FMUState* state) {
  if (state) skyreach_fmu::Session::free_state(*state);
  return fmi3OK;
}

// Runs round(h fs) control samples with the inputs held; h must be a multiple of 1/fs.
fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean, fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation,
                      fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  Instance* in = cast(c);
  if (!in) return fmi3Error;
  if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
  if (terminateSimulation) *terminateSimulation = fmi3False;
  if (earlyReturn) *earlyReturn = fmi3False;
  if (lastSuccessfulTime) *lastSuccessfulTime = currentCommunicationPoint;
  std::string error;
  if (!in->session.step(currentCommunicationPoint, communicationStepSize, "fmi3DoStep", error)) return in->fail(error);
  if (lastSuccessfulTime) *lastSuccessfulTime = in->session.model().time();
  return fmi3OK;
}

// ---- what a co-simulation FMU without events, clocks or derivatives does not provide ----
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return unsupported(instance, "fmi3EnterEventMode"); }
fmi3Status fmi3GetFloat32(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Float32[], size_t) {
  return unsupported(instance, "fmi3GetFloat32");
}
fmi3Status fmi3GetInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int8[], size_t) {
  return unsupported(instance, "fmi3GetInt8");
}
fmi3Status fmi3GetUInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt8[], size_t) {
  return unsupported(instance, "fmi3GetUInt8");
}
fmi3Status fmi3GetInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int16[], size_t) {
  return unsupported(instance, "fmi3GetInt16");
}
fmi3Status fmi3GetUInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt16[], size_t) {
  return unsupported(instance, "fmi3GetUInt16");
}
fmi3Status fmi3GetUInt32(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt32[], size_t) {
  return unsupported(instance, "fmi3GetUInt32");
}
fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Int64[], size_t) {
  return unsupported(instance, "fmi3GetInt64");
}
fmi3Status fmi3GetUInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[], size_t) {
  return unsupported(instance, "fmi3GetUInt64");
}
fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference[], size_t, size_t[], fmi3Binary[], size_t) {
  return unsupported(instance, "fmi3GetBinary");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Clock[]) {
  return unsupported(instance, "fmi3GetClock");
}
fmi3Status fmi3SetFloat32(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float32[], size_t) {
  return unsupported(instance, "fmi3SetFloat32");
}
fmi3Status fmi3SetInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int8[], size_t) {
  return unsupported(instance, "fmi3SetInt8");
}
fmi3Status fmi3SetUInt8(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt8[], size_t) {
  return unsupported(instance, "fmi3SetUInt8");
}
fmi3Status fmi3SetInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int16[], size_t) {
  return unsupported(instance, "fmi3SetInt16");
}
fmi3Status fmi3SetUInt16(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt16[], size_t) {
  return unsupported(instance, "fmi3SetUInt16");
}
fmi3Status fmi3SetUInt32(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt32[], size_t) {
  return unsupported(instance, "fmi3SetUInt32");
}
fmi3Status fmi3SetInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int64[], size_t) {
  return unsupported(instance, "fmi3SetInt64");
}
fmi3Status fmi3SetUInt64(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[], size_t) {
  return unsupported(instance, "fmi3SetUInt64");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference[], size_t, const size_t[], const fmi3Binary[],
                         size_t) {
  return unsupported(instance, "fmi3SetBinary");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Clock[]) {
  return unsupported(instance, "fmi3SetClock");
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference, size_t*) {
  return unsupported(instance, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference, size_t[], fmi3ValueReference[],
                                       size_t[], fmi3DependencyKind[], size_t) {
  return unsupported(instance, "fmi3GetVariableDependencies");
}
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState, size_t*) {
  return unsupported(instance, "fmi3SerializedFMUStateSize");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState, fmi3Byte[], size_t) {
  return unsupported(instance, "fmi3SerializeFMUState");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte[], size_t, fmi3FMUState*) {
  return unsupported(instance, "fmi3DeserializeFMUState");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference[], size_t,
                                        const fmi3ValueReference[], size_t, const fmi3Float64[], size_t, fmi3Float64[],
                                        size_t) {
  return unsupported(instance, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference[], size_t,
                                    const fmi3ValueReference[], size_t, const fmi3Float64[], size_t, fmi3Float64[],
                                    size_t) {
  return unsupported(instance, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterConfigurationMode");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3ExitConfigurationMode");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Float64[],
                                  fmi3IntervalQualifier[]) {
  return unsupported(instance, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[],
                                   fmi3UInt64[], fmi3IntervalQualifier[]) {
  return unsupported(instance, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3Float64[]) {
  return unsupported(instance, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, fmi3UInt64[], fmi3UInt64[]) {
  return unsupported(instance, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
  return unsupported(instance, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[],
                                   const fmi3UInt64[]) {
  return unsupported(instance, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Float64[]) {
  return unsupported(instance, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3UInt64[],
                                const fmi3UInt64[]) {
  return unsupported(instance, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
  return unsupported(instance, "fmi3EvaluateDiscreteStates");
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean*, fmi3Boolean*, fmi3Boolean*, fmi3Boolean*,
                                    fmi3Boolean*, fmi3Float64*) {
  return unsupported(instance, "fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
  return unsupported(instance, "fmi3EnterContinuousTimeMode");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean, fmi3Boolean*, fmi3Boolean*) {
  return unsupported(instance, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64) { return unsupported(instance, "fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t*) {
  return unsupported(instance, "fmi3GetNumberOfEventIndicators");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t*) {
  return unsupported(instance, "fmi3GetNumberOfContinuousStates");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference[], size_t, const fmi3Int32[],
                                    fmi3Float64[], size_t) {
  return unsupported(instance, "fmi3GetOutputDerivatives");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference, fmi3Float64) {
  return unsupported(instance, "fmi3ActivateModelPartition");
}

}  // extern "C"
