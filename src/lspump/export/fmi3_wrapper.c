/* lspump FMI 3.0 model-exchange API on top of fmi_core.c (appended after it).
 * The FMI 3.0 types are declared here with the standard's ABI (no headers needed). Every
 * function of the standard is exported; co-simulation and scheduled execution instantiate
 * nothing, clocks and non-Float64 variables do not exist. */
#include <stdbool.h>
#include <stdint.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef float fmi3Float32;
typedef double fmi3Float64;
typedef int8_t fmi3Int8;
typedef uint8_t fmi3UInt8;
typedef int16_t fmi3Int16;
typedef uint16_t fmi3UInt16;
typedef int32_t fmi3Int32;
typedef uint32_t fmi3UInt32;
typedef int64_t fmi3Int64;
typedef uint64_t fmi3UInt64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef uint8_t fmi3Byte;
typedef const fmi3Byte *fmi3Binary;
typedef bool fmi3Clock;

typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef enum {
  fmi3Independent, fmi3Constant, fmi3Fixed, fmi3Tunable, fmi3Discrete, fmi3Dependent
} fmi3DependencyKind;
typedef enum {
  fmi3IntervalNotYetKnown, fmi3IntervalUnchanged, fmi3IntervalChanged
} fmi3IntervalQualifier;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);
typedef void (*fmi3ClockUpdateCallback)(fmi3InstanceEnvironment);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean *, fmi3Float64 *);
typedef void (*fmi3LockPreemptionCallback)(void);
typedef void (*fmi3UnlockPreemptionCallback)(void);

#define M ((lsp_inst *)instance)
#define NEED_I \
  if (!instance) return fmi3Error

static void lsp_emit3(lsp_inst *m, int status, const char *msg) {
  fmi3LogMessageCallback log = (fmi3LogMessageCallback)m->logger;
  if (log)
    log((fmi3InstanceEnvironment)m->env, (fmi3Status)status,
        status == LSP_OK ? "logAll" : "logStatusError", msg);
}

LSP_EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

LSP_EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn,
                                          size_t nCategories, const fmi3String categories[]) {
  (void)nCategories;
  (void)categories;
  NEED_I;
  M->logging = loggingOn;
  return fmi3OK;
}

LSP_EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                                     fmi3String instantiationToken,
                                                     fmi3String resourcePath,
                                                     fmi3Boolean visible, fmi3Boolean loggingOn,
                                                     fmi3InstanceEnvironment instanceEnvironment,
                                                     fmi3LogMessageCallback logMessage) {
  lsp_inst *m = lsp_new(instanceName, loggingOn);
  (void)resourcePath;
  (void)visible;
  if (!m) return NULL;
  m->emit = lsp_emit3;
  m->logger = (void *)logMessage;
  m->env = instanceEnvironment;
  if (!instantiationToken || strcmp(instantiationToken, LSP_GUID) != 0) {
    lsp_log(m, LSP_ERROR, "instantiation token %s does not match this binary's %s",
            instantiationToken ? instantiationToken : "(null)", LSP_GUID);
    free(m);
    return NULL;
  }
  return m;
}

LSP_EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
    fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
    size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
  (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
  (void)loggingOn; (void)eventModeUsed; (void)earlyReturnAllowed;
  (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables;
  (void)intermediateUpdate;
  if (logMessage)
    logMessage(instanceEnvironment, fmi3Error, "logStatusError",
               "this FMU supports model exchange only");
  return NULL;
}

LSP_EXPORT fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
    fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
    fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
    fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption) {
  (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible;
  (void)loggingOn; (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
  if (logMessage)
    logMessage(instanceEnvironment, fmi3Error, "logStatusError",
               "this FMU supports model exchange only");
  return NULL;
}

LSP_EXPORT void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

LSP_EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance instance,
                                                  fmi3Boolean toleranceDefined,
                                                  fmi3Float64 tolerance, fmi3Float64 startTime,
                                                  fmi3Boolean stopTimeDefined,
                                                  fmi3Float64 stopTime) {
  (void)toleranceDefined;
  (void)tolerance;
  (void)stopTimeDefined;
  (void)stopTime;
  NEED_I;
  M->d.time = startTime;
  M->mode = MODE_INIT;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
  NEED_I;
  M->mode = MODE_EVENT;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
  NEED_I;
  M->mode = MODE_EVENT;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3Terminate(fmi3Instance instance) {
  NEED_I;
  M->mode = MODE_TERMINATED;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3Reset(fmi3Instance instance) {
  NEED_I;
  lsp_reset(M);
  M->mode = MODE_INSTANTIATED;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetFloat64(fmi3Instance instance,
                                     const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, fmi3Float64 values[],
                                     size_t nValues) {
  size_t i;
  NEED_I;
  if (nValues < nValueReferences) return fmi3Error;
  for (i = 0; i < nValueReferences; i++) {
    if (valueReferences[i] == VR_END) { /* the independent variable */
      values[i] = M->d.time;
      continue;
    }
    if (lsp_get(M, valueReferences[i], &values[i])) return fmi3Error;
  }
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3SetFloat64(fmi3Instance instance,
                                     const fmi3ValueReference valueReferences[],
                                     size_t nValueReferences, const fmi3Float64 values[],
                                     size_t nValues) {
  size_t i;
  NEED_I;
  if (nValues < nValueReferences) return fmi3Error;
  for (i = 0; i < nValueReferences; i++)
    if (lsp_set(M, valueReferences[i], values[i])) return fmi3Error;
  return fmi3OK;
}

#define LSP_NO_GET(NAME, T)                                                                  \
  LSP_EXPORT fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, \
                             T values[], size_t nValues) {                                   \
    (void)vr;                                                                                \
    (void)values;                                                                            \
    (void)nValues;                                                                           \
    NEED_I;                                                                                  \
    if (nvr) {                                                                               \
      lsp_log(M, LSP_ERROR, #NAME ": this FMU has no such variables");                       \
      return fmi3Error;                                                                      \
    }                                                                                        \
    return fmi3OK;                                                                           \
  }
LSP_NO_GET(fmi3GetFloat32, fmi3Float32)
LSP_NO_GET(fmi3GetInt8, fmi3Int8)
LSP_NO_GET(fmi3GetUInt8, fmi3UInt8)
LSP_NO_GET(fmi3GetInt16, fmi3Int16)
LSP_NO_GET(fmi3GetUInt16, fmi3UInt16)
LSP_NO_GET(fmi3GetInt32, fmi3Int32)
LSP_NO_GET(fmi3GetUInt32, fmi3UInt32)
LSP_NO_GET(fmi3GetInt64, fmi3Int64)
LSP_NO_GET(fmi3GetUInt64, fmi3UInt64)
LSP_NO_GET(fmi3GetBoolean, fmi3Boolean)
LSP_NO_GET(fmi3GetString, fmi3String)
LSP_NO_GET(fmi3SetFloat32, const fmi3Float32)
LSP_NO_GET(fmi3SetInt8, const fmi3Int8)
LSP_NO_GET(fmi3SetUInt8, const fmi3UInt8)
LSP_NO_GET(fmi3SetInt16, const fmi3Int16)
LSP_NO_GET(fmi3SetUInt16, const fmi3UInt16)
LSP_NO_GET(fmi3SetInt32, const fmi3Int32)
LSP_NO_GET(fmi3SetUInt32, const fmi3UInt32)
LSP_NO_GET(fmi3SetInt64, const fmi3Int64)
LSP_NO_GET(fmi3SetUInt64, const fmi3UInt64)
LSP_NO_GET(fmi3SetBoolean, const fmi3Boolean)
LSP_NO_GET(fmi3SetString, const fmi3String)

#define LSP_NO_VARS3(NAME, ...)                                                              \
  LSP_EXPORT fmi3Status NAME(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, \
                             __VA_ARGS__) {                                                  \
    (void)vr;                                                                                \
    NEED_I;                                                                                  \
    if (nvr) {                                                                               \
      lsp_log(M, LSP_ERROR, #NAME ": this FMU has no such variables");                       \
      return fmi3Error;                                                                      \
    }                                                                                        \
    return fmi3OK;                                                                           \
  }
LSP_NO_VARS3(fmi3GetBinary, size_t valueSizes[], fmi3Binary values[], size_t nValues)
LSP_NO_VARS3(fmi3SetBinary, const size_t valueSizes[], const fmi3Binary values[],
             size_t nValues)
LSP_NO_VARS3(fmi3GetClock, fmi3Clock values[])
LSP_NO_VARS3(fmi3SetClock, const fmi3Clock values[])
LSP_NO_VARS3(fmi3GetIntervalDecimal, fmi3Float64 intervals[], fmi3IntervalQualifier q[])
LSP_NO_VARS3(fmi3GetIntervalFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
             fmi3IntervalQualifier q[])
LSP_NO_VARS3(fmi3GetShiftDecimal, fmi3Float64 shifts[])
LSP_NO_VARS3(fmi3GetShiftFraction, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
LSP_NO_VARS3(fmi3SetIntervalDecimal, const fmi3Float64 intervals[])
LSP_NO_VARS3(fmi3SetIntervalFraction, const fmi3UInt64 counters[],
             const fmi3UInt64 resolutions[])
LSP_NO_VARS3(fmi3SetShiftDecimal, const fmi3Float64 shifts[])
LSP_NO_VARS3(fmi3SetShiftFraction, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])

/* dependencies: dense (every derivative and output may depend on every state and input) */
LSP_EXPORT fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                                          fmi3ValueReference valueReference,
                                                          size_t *nDependencies) {
  NEED_I;
  if (valueReference < VR_DER) *nDependencies = 0; /* a state */
  else if ((valueReference >= VR_DER && valueReference < VR_U) ||
           (valueReference >= VR_Y && valueReference < VR_P))
    *nDependencies = LSP_NX + LSP_NU;
  else *nDependencies = 0;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetVariableDependencies(fmi3Instance instance,
                                                  fmi3ValueReference dependent,
                                                  size_t elementIndicesOfDependent[],
                                                  fmi3ValueReference independents[],
                                                  size_t elementIndicesOfIndependents[],
                                                  fmi3DependencyKind dependencyKinds[],
                                                  size_t nDependencies) {
  size_t k;
  (void)dependent;
  NEED_I;
  for (k = 0; k < nDependencies && k < (size_t)(LSP_NX + LSP_NU); k++) {
    elementIndicesOfDependent[k] = 0;
    independents[k] = k < LSP_NX ? (fmi3ValueReference)k
                                 : (fmi3ValueReference)(VR_U + (k - LSP_NX));
    elementIndicesOfIndependents[k] = 0;
    dependencyKinds[k] = fmi3Dependent;
  }
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
  NEED_I;
  if (!FMUState) return fmi3Error;
  *FMUState = lsp_state_get(M, *FMUState);
  return *FMUState ? fmi3OK : fmi3Error;
}

LSP_EXPORT fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
  NEED_I;
  if (!FMUState) return fmi3Error;
  memcpy(&M->d, FMUState, sizeof(lsp_data));
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
  (void)instance;
  if (FMUState && *FMUState) {
    free(*FMUState);
    *FMUState = NULL;
  }
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                                 size_t *size) {
  (void)instance;
  (void)FMUState;
  *size = LSP_SERIAL_SIZE;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                            fmi3Byte serializedState[], size_t size) {
  NEED_I;
  return lsp_serialize(M, FMUState, serializedState, size) ? fmi3Error : fmi3OK;
}

LSP_EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance instance,
                                              const fmi3Byte serializedState[], size_t size,
                                              fmi3FMUState *FMUState) {
  NEED_I;
  *FMUState = lsp_deserialize(M, serializedState, size);
  return *FMUState ? fmi3OK : fmi3Error;
}

LSP_EXPORT fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance,
                                                   const fmi3ValueReference unknowns[],
                                                   size_t nUnknowns,
                                                   const fmi3ValueReference knowns[],
                                                   size_t nKnowns, const fmi3Float64 seed[],
                                                   size_t nSeed, fmi3Float64 sensitivity[],
                                                   size_t nSensitivity) {
  NEED_I;
  if (nSeed != nKnowns || nSensitivity != nUnknowns) return fmi3Error;
  return lsp_directional(M, unknowns, nUnknowns, knowns, nKnowns, seed, sensitivity)
             ? fmi3Error
             : fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance,
                                               const fmi3ValueReference unknowns[],
                                               size_t nUnknowns,
                                               const fmi3ValueReference knowns[], size_t nKnowns,
                                               const fmi3Float64 seed[], size_t nSeed,
                                               fmi3Float64 sensitivity[], size_t nSensitivity) {
  /* sensitivity_j = sum_i seed_i d(unknown_i)/d(known_j): one directional derivative per known */
  size_t i, j;
  double e, col;
  NEED_I;
  if (nSeed != nUnknowns || nSensitivity != nKnowns) return fmi3Error;
  for (j = 0; j < nKnowns; j++) {
    double s = 0.0;
    e = 1.0;
    for (i = 0; i < nUnknowns; i++) {
      if (lsp_directional(M, &unknowns[i], 1, &knowns[j], 1, &e, &col)) return fmi3Error;
      s += seed[i] * col;
    }
    sensitivity[j] = s;
  }
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
  NEED_I;
  return fmi3OK; /* no structural parameters */
}

LSP_EXPORT fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
  NEED_I;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) {
  NEED_I;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance,
                                               fmi3Boolean *discreteStatesNeedUpdate,
                                               fmi3Boolean *terminateSimulation,
                                               fmi3Boolean *nominalsOfContinuousStatesChanged,
                                               fmi3Boolean *valuesOfContinuousStatesChanged,
                                               fmi3Boolean *nextEventTimeDefined,
                                               fmi3Float64 *nextEventTime) {
  NEED_I;
  if (discreteStatesNeedUpdate) *discreteStatesNeedUpdate = false;
  if (terminateSimulation) *terminateSimulation = false;
  if (nominalsOfContinuousStatesChanged) *nominalsOfContinuousStatesChanged = false;
  if (valuesOfContinuousStatesChanged) *valuesOfContinuousStatesChanged = false;
  if (nextEventTimeDefined) *nextEventTimeDefined = false;
  if (nextEventTime) *nextEventTime = 0.0;
  return fmi3OK;
}

/* ------------------------------------------------------------------ model exchange */
LSP_EXPORT fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
  NEED_I;
  M->mode = MODE_CONT;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                                  fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                                  fmi3Boolean *enterEventMode,
                                                  fmi3Boolean *terminateSimulation) {
  (void)noSetFMUStatePriorToCurrentPoint;
  NEED_I;
  if (enterEventMode) *enterEventMode = false;
  if (terminateSimulation) *terminateSimulation = false;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
  NEED_I;
  M->d.time = time;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3SetContinuousStates(fmi3Instance instance,
                                              const fmi3Float64 continuousStates[],
                                              size_t nContinuousStates) {
  NEED_I;
  if (nContinuousStates != LSP_NX) return fmi3Error;
  memcpy(M->d.x, continuousStates, sizeof(double) * LSP_NX);
  lsp_dirty(M);
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance,
                                                        fmi3Float64 derivatives[],
                                                        size_t nContinuousStates) {
  NEED_I;
  if (nContinuousStates != LSP_NX || lsp_eval(M, 0)) return fmi3Error;
  memcpy(derivatives, M->d.f, sizeof(double) * LSP_NX);
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetEventIndicators(fmi3Instance instance,
                                             fmi3Float64 eventIndicators[],
                                             size_t nEventIndicators) {
  (void)eventIndicators;
  return (instance && nEventIndicators == 0) ? fmi3OK : fmi3Error;
}

LSP_EXPORT fmi3Status fmi3GetContinuousStates(fmi3Instance instance,
                                              fmi3Float64 continuousStates[],
                                              size_t nContinuousStates) {
  NEED_I;
  if (nContinuousStates != LSP_NX) return fmi3Error;
  memcpy(continuousStates, M->d.x, sizeof(double) * LSP_NX);
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance,
                                                        fmi3Float64 nominals[],
                                                        size_t nContinuousStates) {
  NEED_I;
  if (nContinuousStates != LSP_NX) return fmi3Error;
  memcpy(nominals, LSP_NOMINAL, sizeof(double) * LSP_NX);
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance,
                                                     size_t *nEventIndicators) {
  NEED_I;
  *nEventIndicators = 0;
  return fmi3OK;
}

LSP_EXPORT fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance,
                                                      size_t *nContinuousStates) {
  NEED_I;
  *nContinuousStates = LSP_NX;
  return fmi3OK;
}

/* ------------------------------------------------------------------ not this FMU's */
LSP_EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance instance) {
  (void)instance;
  return fmi3Error;
}

LSP_EXPORT fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance,
                                               const fmi3ValueReference valueReferences[],
                                               size_t nValueReferences, const fmi3Int32 orders[],
                                               fmi3Float64 values[], size_t nValues) {
  (void)instance; (void)valueReferences; (void)nValueReferences; (void)orders; (void)values;
  (void)nValues;
  return fmi3Error;
}

LSP_EXPORT fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                                 fmi3Float64 communicationStepSize,
                                 fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                 fmi3Boolean *eventHandlingNeeded,
                                 fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                                 fmi3Float64 *lastSuccessfulTime) {
  (void)instance; (void)currentCommunicationPoint; (void)communicationStepSize;
  (void)noSetFMUStatePriorToCurrentPoint; (void)eventHandlingNeeded; (void)terminateSimulation;
  (void)earlyReturn; (void)lastSuccessfulTime;
  return fmi3Error;
}

LSP_EXPORT fmi3Status fmi3ActivateModelPartition(fmi3Instance instance,
                                                 fmi3ValueReference clockReference,
                                                 fmi3Float64 activationTime) {
  (void)instance; (void)clockReference; (void)activationTime;
  return fmi3Error;
}
