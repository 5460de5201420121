/* lspump FMI 2.0 model-exchange API on top of fmi_core.c (appended after it).
 * The FMI 2.0 types are declared here with the standard's ABI (no headers needed). */

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
#define fmi2True 1
#define fmi2False 0

typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);
typedef struct {
  const fmi2CallbackLogger logger;
  const fmi2CallbackAllocateMemory allocateMemory;
  const fmi2CallbackFreeMemory freeMemory;
  const fmi2StepFinished stepFinished;
  const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
  fmi2Boolean newDiscreteStatesNeeded;
  fmi2Boolean terminateSimulation;
  fmi2Boolean nominalsOfContinuousStatesChanged;
  fmi2Boolean valuesOfContinuousStatesChanged;
  fmi2Boolean nextEventTimeDefined;
  fmi2Real nextEventTime;
} fmi2EventInfo;

#define M ((lsp_inst *)c)
#define NEED_C \
  if (!c) return fmi2Error

static void lsp_emit2(lsp_inst *m, int status, const char *msg) {
  fmi2CallbackLogger log = (fmi2CallbackLogger)m->logger;
  if (log)
    log((fmi2ComponentEnvironment)m->env, m->name, (fmi2Status)status,
        status == LSP_OK ? "logAll" : "logStatusError", "%s", msg);
}

LSP_EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
LSP_EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

LSP_EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                                          const fmi2String categories[]) {
  (void)n;
  (void)categories;
  NEED_C;
  M->logging = loggingOn;
  return fmi2OK;
}

LSP_EXPORT fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType,
                                         fmi2String fmuGUID, fmi2String fmuResourceLocation,
                                         const fmi2CallbackFunctions *functions,
                                         fmi2Boolean visible, fmi2Boolean loggingOn) {
  lsp_inst *m = lsp_new(instanceName, loggingOn);
  (void)fmuResourceLocation;
  (void)visible;
  if (!m) return NULL;
  m->emit = lsp_emit2;
  if (functions) {
    m->logger = (void *)functions->logger;
    m->env = functions->componentEnvironment;
  }
  if (fmuType != fmi2ModelExchange) {
    lsp_log(m, LSP_ERROR, "this FMU supports model exchange only");
    free(m);
    return NULL;
  }
  if (!fmuGUID || strcmp(fmuGUID, LSP_GUID) != 0) {
    lsp_log(m, LSP_ERROR, "GUID %s does not match this binary's %s",
            fmuGUID ? fmuGUID : "(null)", LSP_GUID);
    free(m);
    return NULL;
  }
  return m;
}

LSP_EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

LSP_EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                                          fmi2Real tolerance, fmi2Real startTime,
                                          fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  (void)toleranceDefined;
  (void)tolerance;
  (void)stopTimeDefined;
  (void)stopTime;
  NEED_C;
  M->d.time = startTime;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
  NEED_C;
  M->mode = MODE_INIT;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  NEED_C;
  M->mode = MODE_EVENT;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
  NEED_C;
  M->mode = MODE_TERMINATED;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2Reset(fmi2Component c) {
  NEED_C;
  lsp_reset(M);
  M->mode = MODE_INSTANTIATED;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  fmi2Real value[]) {
  size_t i;
  NEED_C;
  for (i = 0; i < nvr; i++)
    if (lsp_get(M, vr[i], &value[i])) return fmi2Error;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                  const fmi2Real value[]) {
  size_t i;
  NEED_C;
  for (i = 0; i < nvr; i++)
    if (lsp_set(M, vr[i], value[i])) return fmi2Error;
  return fmi2OK;
}

#define LSP_NO_VARS(NAME, T)                                                                 \
  LSP_EXPORT fmi2Status NAME(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,     \
                             T v[]) {                                                        \
    (void)vr;                                                                                \
    (void)v;                                                                                 \
    NEED_C;                                                                                  \
    if (nvr) {                                                                               \
      lsp_log(M, LSP_ERROR, #NAME ": this FMU has no such variables");                       \
      return fmi2Error;                                                                      \
    }                                                                                        \
    return fmi2OK;                                                                           \
  }
LSP_NO_VARS(fmi2GetInteger, fmi2Integer)
LSP_NO_VARS(fmi2GetBoolean, fmi2Boolean)
LSP_NO_VARS(fmi2GetString, fmi2String)
LSP_NO_VARS(fmi2SetInteger, const fmi2Integer)
LSP_NO_VARS(fmi2SetBoolean, const fmi2Boolean)
LSP_NO_VARS(fmi2SetString, const fmi2String)

LSP_EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
  NEED_C;
  if (!state) return fmi2Error;
  *state = lsp_state_get(M, *state);
  return *state ? fmi2OK : fmi2Error;
}

LSP_EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
  NEED_C;
  if (!state) return fmi2Error;
  memcpy(&M->d, state, sizeof(lsp_data));
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
  (void)c;
  if (state && *state) {
    free(*state);
    *state = NULL;
  }
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state,
                                                 size_t *size) {
  (void)c;
  (void)state;
  *size = LSP_SERIAL_SIZE;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state,
                                            fmi2Byte bytes[], size_t size) {
  NEED_C;
  return lsp_serialize(M, state, (unsigned char *)bytes, size) ? fmi2Error : fmi2OK;
}

LSP_EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[],
                                              size_t size, fmi2FMUstate *state) {
  NEED_C;
  *state = lsp_deserialize(M, (const unsigned char *)bytes, size);
  return *state ? fmi2OK : fmi2Error;
}

LSP_EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c,
                                                   const fmi2ValueReference vUnknown_ref[],
                                                   size_t nUnknown,
                                                   const fmi2ValueReference vKnown_ref[],
                                                   size_t nKnown, const fmi2Real dvKnown[],
                                                   fmi2Real dvUnknown[]) {
  NEED_C;
  return lsp_directional(M, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown)
             ? fmi2Error
             : fmi2OK;
}

/* ------------------------------------------------------------------ model exchange */
LSP_EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) {
  NEED_C;
  M->mode = MODE_EVENT;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
  NEED_C;
  if (!info) return fmi2Error;
  memset(info, 0, sizeof *info); /* no discrete states, no time events */
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
  NEED_C;
  M->mode = MODE_CONT;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c,
                                                  fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                                  fmi2Boolean *enterEventMode,
                                                  fmi2Boolean *terminateSimulation) {
  (void)noSetFMUStatePriorToCurrentPoint;
  NEED_C;
  if (enterEventMode) *enterEventMode = fmi2False;
  if (terminateSimulation) *terminateSimulation = fmi2False;
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) {
  NEED_C;
  M->d.time = time; /* autonomous model: nothing to invalidate */
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
  NEED_C;
  if (nx != LSP_NX) return fmi2Error;
  memcpy(M->d.x, x, sizeof(double) * LSP_NX);
  lsp_dirty(M);
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx) {
  NEED_C;
  if (nx != LSP_NX || lsp_eval(M, 0)) return fmi2Error;
  memcpy(derivatives, M->d.f, sizeof(double) * LSP_NX);
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[],
                                             size_t ni) {
  (void)eventIndicators;
  return (c && ni == 0) ? fmi2OK : fmi2Error;
}

LSP_EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
  NEED_C;
  if (nx != LSP_NX) return fmi2Error;
  memcpy(x, M->d.x, sizeof(double) * LSP_NX);
  return fmi2OK;
}

LSP_EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[],
                                                        size_t nx) {
  NEED_C;
  if (nx != LSP_NX) return fmi2Error;
  memcpy(x_nominal, LSP_NOMINAL, sizeof(double) * LSP_NX);
  return fmi2OK;
}
