// The few MuJoCo calls the tasks make, behind a flat C interface that Rust can declare without
// knowing mjModel's or mjData's layout. The layout is the one of the headers this file is
// compiled against (the pinned MuJoCo); the library itself is opened at run time with dlopen,
// so that a build with the backend still starts, and says what is missing, on a machine
// without MuJoCo. `ebg_open` refuses a library of another version than the headers', since
// the field offsets below would be wrong for it.
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

static struct {
  int (*version)(void);
  void (*default_vfs)(mjVFS*);
  int (*add_buffer_vfs)(mjVFS*, const char*, const void*, int);
  void (*delete_vfs)(mjVFS*);
  mjModel* (*load_xml)(const char*, const mjVFS*, char*, int);
  void (*delete_model)(mjModel*);
  mjData* (*make_data)(const mjModel*);
  void (*delete_data)(mjData*);
  void (*reset_data)(const mjModel*, mjData*);
  void (*forward)(const mjModel*, mjData*);
  void (*step)(const mjModel*, mjData*);
  void (*rne_post_constraint)(const mjModel*, mjData*);
} mj;

static void* library = NULL;

// Warnings (a bad state that MuJoCo answers by resetting the data, say) are recorded in
// mjData.warning; the default handler would also print them and write MUJOCO_LOG.TXT into the
// working directory of every run.
static void quiet_warning(const char* message) { (void)message; }

#define EBG_SYMBOL(field, name)                                                   \
  do {                                                                            \
    *(void**)(&mj.field) = dlsym(handle, name);                                   \
    if (!mj.field) {                                                              \
      snprintf(error, error_size, "%s has no symbol %s", path, name);             \
      dlclose(handle);                                                            \
      return -1;                                                                  \
    }                                                                             \
  } while (0)

// Opens the MuJoCo library at `path` (once per process). 0 on success; otherwise -1 and a
// message in `error`.
int ebg_open(const char* path, char* error, int error_size) {
  if (library) return 0;
  void* handle = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    snprintf(error, error_size, "%s", dlerror());
    return -1;
  }
  EBG_SYMBOL(version, "mj_version");
  EBG_SYMBOL(default_vfs, "mj_defaultVFS");
  EBG_SYMBOL(add_buffer_vfs, "mj_addBufferVFS");
  EBG_SYMBOL(delete_vfs, "mj_deleteVFS");
  EBG_SYMBOL(load_xml, "mj_loadXML");
  EBG_SYMBOL(delete_model, "mj_deleteModel");
  EBG_SYMBOL(make_data, "mj_makeData");
  EBG_SYMBOL(delete_data, "mj_deleteData");
  EBG_SYMBOL(reset_data, "mj_resetData");
  EBG_SYMBOL(forward, "mj_forward");
  EBG_SYMBOL(step, "mj_step");
  EBG_SYMBOL(rne_post_constraint, "mj_rnePostConstraint");
  if (mj.version() != mjVERSION_HEADER) {
    snprintf(error, error_size,
             "%s is MuJoCo %d, but this build was compiled against the headers of %d",
             path, mj.version(), mjVERSION_HEADER);
    dlclose(handle);
    return -1;
  }
  void (**warning)(const char*) = (void (**)(const char*))dlsym(handle, "mju_user_warning");
  if (warning) *warning = quiet_warning;
  library = handle;
  return 0;
}

int ebg_header_version(void) { return mjVERSION_HEADER; }

// Sizes and the arrays the tasks read, as pointers into the model and the data. mjData's arrays
// are allocated once by mj_makeData, so the pointers hold for the data's life.
typedef struct {
  int64_t nq, nv, nu, nbody;
  double timestep;
  const double* qpos0;
  const double* body_mass;
  const double* ctrlrange;
  const double* gear;
  double* qpos;
  double* qvel;
  double* ctrl;
  const double* xpos;
  const double* xipos;
  const double* cinert;
  const double* cvel;
  const double* qfrc_actuator;
  const double* cfrc_ext;
} ebg_view;

// Compiles the MJCF text `xml` (a model without includes or meshes) into a model; NULL and a
// message in `error` if MuJoCo refuses it.
mjModel* ebg_load(const char* name, const char* xml, int length, char* error, int error_size) {
  mjVFS vfs;
  mj.default_vfs(&vfs);
  if (mj.add_buffer_vfs(&vfs, name, xml, length) != 0) {
    snprintf(error, error_size, "could not add %s to MuJoCo's virtual file system", name);
    mj.delete_vfs(&vfs);
    return NULL;
  }
  mjModel* model = mj.load_xml(name, &vfs, error, error_size);
  mj.delete_vfs(&vfs);
  return model;
}

void ebg_delete_model(mjModel* model) { mj.delete_model(model); }

mjData* ebg_make_data(const mjModel* m, ebg_view* view) {
  mjData* d = mj.make_data(m);
  if (!d) return NULL;
  view->nq = m->nq;
  view->nv = m->nv;
  view->nu = m->nu;
  view->nbody = m->nbody;
  view->timestep = m->opt.timestep;
  view->qpos0 = m->qpos0;
  view->body_mass = m->body_mass;
  view->ctrlrange = m->actuator_ctrlrange;
  view->gear = m->actuator_gear;
  view->qpos = d->qpos;
  view->qvel = d->qvel;
  view->ctrl = d->ctrl;
  view->xpos = d->xpos;
  view->xipos = d->xipos;
  view->cinert = d->cinert;
  view->cvel = d->cvel;
  view->qfrc_actuator = d->qfrc_actuator;
  view->cfrc_ext = d->cfrc_ext;
  return d;
}

void ebg_delete_data(mjData* d) { mj.delete_data(d); }

// Gymnasium's MujocoEnv.reset then set_state: the data back to the model's defaults, then the
// given position and velocity, and the derived quantities recomputed.
void ebg_reset_to(const mjModel* m, mjData* d, const double* qpos, const double* qvel) {
  mj.reset_data(m, d);
  memcpy(d->qpos, qpos, sizeof(double) * m->nq);
  memcpy(d->qvel, qvel, sizeof(double) * m->nv);
  mj.forward(m, d);
}

// Gymnasium's MujocoEnv.do_simulation: `frames` steps under the current control, then the
// contact forces (cfrc_ext) that mj_step leaves uncomputed.
void ebg_step(const mjModel* m, mjData* d, int frames) {
  for (int i = 0; i < frames; i++) mj.step(m, d);
  mj.rne_post_constraint(m, d);
}

// How many warnings of any kind MuJoCo raised on this data since its last reset.
int ebg_warnings(const mjData* d) {
  int total = 0;
  for (int i = 0; i < mjNWARNING; i++) total += d->warning[i].number;
  return total;
}
