/* ospray-worker: OSPRay 3's SciVis renderer as a long-lived peer of scripts/peer-bench.
 *
 * Usage: ospray-worker SCENE IMAGE.pfm
 *
 * SCENE is a small text description that peer-bench writes beside `whitted export-direct`'s
 * files: one statement a line, `#` starts a comment, mesh paths relative to SCENE's folder.
 *
 *   image WIDTH HEIGHT SPP
 *   camera PX PY PZ  TX TY TZ  UX UY UZ  FOVY   position, target, up, vertical fov in degrees
 *   light PX PY PZ  R G B                      a point light of intensity R G B (W/sr)
 *   mesh R G B FILE.obj                        an OBJ mesh (v, vn, f) of diffuse albedo R G B
 *
 * The worker starts OSPRay's cpu device ("init"), loads the meshes and creates the OSPRay
 * objects ("load"), commits them once ("commit": the BVHs are built in the commits of the
 * group and the world), renders one frame ("first"), writes it to IMAGE.pfm (linear RGB; PFM
 * stores rows bottom to top, which is also the order of OSPRay's framebuffer) and prints one
 * JSON line with those times in seconds and OSPRay's version. Then every line `render` on
 * standard input renders the frame again and is answered by {"render": seconds}, the time of
 * ospRenderFrame + ospWait alone. `quit` or the end of input ends the worker. An OSPRay error, an OSPRay warning
 * (warnings are made errors, so that a misspelt or mistyped parameter cannot pass unseen)
 * or bad input ends it with a message on standard error and exit status 1.
 *
 * The settings make SciVis compute what whitted and Mitsuba compute for the same description,
 * L = rho/pi * I cos(theta) / d^2 with a hard shadow, and nothing else: one frame of SPP
 * samples per pixel, box filter, no ambient occlusion or ambient light, the light invisible
 * to camera rays, black background, no accumulation, no tone mapping.
 */
#define _POSIX_C_SOURCE 200809L

#include <ospray/ospray.h>
#include <ospray/ospray_util.h>

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* One mesh while it is read: positions, normals (sharing the positions' indices) and
 * triangles (0-based indices). */
typedef struct {
  float *v, *n;
  uint32_t *f;
  size_t nv, nn, nf, capv, capn, capf;
  int normals; /* -1: no face yet; 0: faces without normals; 1: with */
} Mesh;

typedef struct {
  float rho[3];
  char *file;
} MeshRef;

/* Everything the worker creates, in one place, so that every exit can free it. */
static struct {
  int width, height, spp;
  float cam[10];  /* position, target, up, fovy */
  float light[6]; /* position, intensity */
  MeshRef *meshes;
  size_t nmeshes, capmeshes;
  Mesh mesh; /* the one being read */
  char *line;
  size_t linecap;
  FILE *fp;
  OSPDevice device;
  OSPGeometry *geoms;
  OSPMaterial *mats;
  OSPGeometricModel *models;
  size_t nobjects;
  OSPGroup group;
  OSPInstance instance;
  OSPLight light_obj;
  OSPWorld world;
  OSPRenderer renderer;
  OSPCamera camera;
  OSPFrameBuffer fb;
  OSPMaterial first_material;
} W;

/* The first error OSPRay reported through the device's error callback. */
static OSPError osp_error = OSP_NO_ERROR;
static char osp_message[2048];

static void free_mesh(void)
{
  free(W.mesh.v);
  free(W.mesh.n);
  free(W.mesh.f);
  memset(&W.mesh, 0, sizeof W.mesh);
  W.mesh.normals = -1;
}

static void release_all(void)
{
  size_t i;
  if (W.fp)
    fclose(W.fp);
  W.fp = NULL;
  free(W.line);
  W.line = NULL;
  free_mesh();
  for (i = 0; i < W.nobjects; i++) {
    ospRelease(W.models[i]);
    ospRelease(W.mats[i]);
    ospRelease(W.geoms[i]);
  }
  free(W.models);
  free(W.mats);
  free(W.geoms);
  W.models = NULL, W.mats = NULL, W.geoms = NULL, W.nobjects = 0;
  ospRelease(W.fb);
  ospRelease(W.camera);
  ospRelease(W.renderer);
  ospRelease(W.world);
  ospRelease(W.light_obj);
  ospRelease(W.instance);
  ospRelease(W.group);
  ospRelease(W.first_material);
  W.first_material = NULL;
  W.fb = NULL, W.camera = NULL, W.renderer = NULL, W.world = NULL;
  W.light_obj = NULL, W.instance = NULL, W.group = NULL;
  if (W.device) {
    ospDeviceRelease(W.device);
    ospShutdown();
    W.device = NULL;
  }
  for (i = 0; i < W.nmeshes; i++)
    free(W.meshes[i].file);
  free(W.meshes);
  W.meshes = NULL, W.nmeshes = 0;
}

static void die(const char *fmt, ...)
{
  va_list ap;
  fputs("ospray-worker: error: ", stderr);
  va_start(ap, fmt);
  vfprintf(stderr, fmt, ap);
  va_end(ap);
  fputc('\n', stderr);
  release_all();
  exit(1);
}

static const char *error_name(OSPError e)
{
  switch (e) {
  case OSP_NO_ERROR: return "no error";
  case OSP_UNKNOWN_ERROR: return "an error";
  case OSP_INVALID_ARGUMENT: return "an invalid argument";
  case OSP_INVALID_OPERATION: return "an invalid operation";
  case OSP_OUT_OF_MEMORY: return "out of memory";
  case OSP_UNSUPPORTED_CPU: return "an unsupported CPU";
  case OSP_VERSION_MISMATCH: return "a version mismatch";
  default: return "an error";
  }
}

static void on_error(void *user, OSPError e, const char *details)
{
  size_t n;
  (void)user;
  if (osp_error != OSP_NO_ERROR)
    return; /* keep the first */
  osp_error = e;
  snprintf(osp_message, sizeof osp_message, "%s", details ? details : "(no details)");
  n = strlen(osp_message);
  while (n > 0 && (osp_message[n - 1] == '\n' || osp_message[n - 1] == ' '))
    osp_message[--n] = '\0';
}

static void on_status(void *user, const char *message)
{
  (void)user;
  fprintf(stderr, "ospray-worker: OSPRay says: %s", message);
}

/* Stops with OSPRay's message if it reported an error while doing `what`. */
static void check(const char *what)
{
  if (osp_error != OSP_NO_ERROR)
    die("OSPRay reported %s while %s: %s", error_name(osp_error), what, osp_message);
}

/* Stops if OSPRay reported an error or returned no object (an unknown type, a failure). */
static void *need(void *obj, const char *what)
{
  check(what);
  if (!obj)
    die("OSPRay returned no object while %s", what);
  return obj;
}

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* `p` (capacity *cap items of `size` bytes) with room for `want` items. */
static void *grow(void *p, size_t *cap, size_t want, size_t size)
{
  void *q;
  size_t c = *cap ? *cap : 256;
  if (want <= *cap)
    return p;
  while (c < want)
    c *= 2;
  q = realloc(p, c * size);
  if (!q)
    die("out of memory (%zu items of %zu bytes)", c, size);
  *cap = c;
  return q;
}

/* ---- reading the scene and the meshes ------------------------------------------------ */

static char *skip_space(char *s)
{
  while (*s == ' ' || *s == '\t')
    s++;
  return s;
}

/* Whether only spaces, a line end or a comment are left. */
static int at_end(const char *s)
{
  while (*s == ' ' || *s == '\t' || *s == '\r' || *s == '\n')
    s++;
  return *s == '\0' || *s == '#';
}

/* Whether `s` starts with the word `w` followed by a space or tab; if so, skips it. */
static int word(char **s, const char *w)
{
  size_t n = strlen(w);
  if (strncmp(*s, w, n) || ((*s)[n] != ' ' && (*s)[n] != '\t'))
    return 0;
  *s += n;
  return 1;
}

/* Reads `count` finite floats from *s, advancing it; 0 on a missing or bad number. */
static int read_floats(char **s, int count, float *out)
{
  int i;
  for (i = 0; i < count; i++) {
    char *end;
    double x;
    errno = 0;
    x = strtod(*s, &end);
    if (end == *s || errno == ERANGE || !isfinite(x) || fabs(x) > 3.0e38)
      return 0;
    out[i] = (float)x;
    *s = end;
  }
  return 1;
}

/* An OBJ index (1-based, or negative: relative to the `count` items so far) as 0-based. */
static int obj_index(char **s, size_t count, uint32_t *out)
{
  char *end;
  long long k;
  errno = 0;
  k = strtoll(*s, &end, 10);
  if (end == *s || errno == ERANGE || k == 0)
    return 0;
  *s = end;
  if (k < 0)
    k += (long long)count + 1;
  if (k < 1 || (unsigned long long)k > count)
    return 0;
  *out = (uint32_t)(k - 1);
  return 1;
}

/* Stops with `path:line: message` (the line quoted, cut short). */
static void bad_line(const char *path, long lineno, const char *what)
{
  size_t n = strcspn(W.line, "\r\n");
  die("%s:%ld: %s: \"%.*s%s\"", path, lineno, what, (int)(n > 60 ? 60 : n), W.line,
      n > 60 ? "..." : "");
}

/* One face corner: v, v/t, v//n or v/t/n. */
static void read_corner(char **s, const char *path, long lineno, uint32_t *vi)
{
  Mesh *m = &W.mesh;
  uint32_t ti, ni;
  int has_n = 0;
  if (!obj_index(s, m->nv, vi))
    bad_line(path, lineno, "bad or out-of-range position index");
  if (**s == '/') {
    (*s)++;
    if (**s != '/' && !obj_index(s, UINT32_MAX, &ti))
      bad_line(path, lineno, "bad texture index");
    if (**s == '/') {
      (*s)++;
      if (!obj_index(s, m->nn, &ni))
        bad_line(path, lineno, "bad or out-of-range normal index");
      if (ni != *vi)
        bad_line(path, lineno,
            "a corner's normal index differs from its position index (the worker reads "
            "`whitted export-direct` meshes, whose normals pair up with the positions)");
      has_n = 1;
    }
  }
  if (**s != '\0' && **s != ' ' && **s != '\t' && **s != '\r' && **s != '\n')
    bad_line(path, lineno, "bad face corner");
  if (m->normals < 0)
    m->normals = has_n;
  else if (m->normals != has_n)
    bad_line(path, lineno, "some faces have normals and some do not");
}

/* Opens the text file `path` for next_line. */
static void open_text(const char *path)
{
  W.fp = fopen(path, "r");
  if (!W.fp)
    die("cannot open %s: %s", path, strerror(errno));
}

/* The next line of W.fp that is neither blank nor a comment, past its leading spaces, with
 * its number in *lineno; NULL at the end of the file (which is then closed). */
static char *next_line(const char *path, long *lineno)
{
  while (getline(&W.line, &W.linecap, W.fp) != -1) {
    char *s = skip_space(W.line);
    ++*lineno;
    if (!at_end(s))
      return s;
  }
  if (ferror(W.fp))
    die("reading %s: %s", path, strerror(errno));
  fclose(W.fp);
  W.fp = NULL;
  return NULL;
}

/* Reads the OBJ file `path` into W.mesh. Polygons become triangle fans. */
static void read_obj(const char *path)
{
  Mesh *m = &W.mesh;
  long lineno = 0;
  char *s;
  free_mesh();
  open_text(path);
  while ((s = next_line(path, &lineno)) != NULL) {
    if (word(&s, "v")) {
      m->v = grow(m->v, &m->capv, 3 * (m->nv + 1), sizeof *m->v);
      if (!read_floats(&s, 3, m->v + 3 * m->nv) || !at_end(s))
        bad_line(path, lineno, "a position needs 3 finite numbers");
      m->nv++;
    } else if (word(&s, "vn")) {
      m->n = grow(m->n, &m->capn, 3 * (m->nn + 1), sizeof *m->n);
      if (!read_floats(&s, 3, m->n + 3 * m->nn) || !at_end(s))
        bad_line(path, lineno, "a normal needs 3 finite numbers");
      m->nn++;
    } else if (word(&s, "f")) {
      uint32_t first = 0, prev = 0, vi;
      int k;
      for (k = 0; !at_end(s); k++) {
        s = skip_space(s);
        read_corner(&s, path, lineno, &vi);
        if (k == 0)
          first = vi;
        if (k >= 2) {
          m->f = grow(m->f, &m->capf, 3 * (m->nf + 1), sizeof *m->f);
          m->f[3 * m->nf] = first, m->f[3 * m->nf + 1] = prev, m->f[3 * m->nf + 2] = vi;
          m->nf++;
        }
        prev = vi;
      }
      if (k < 3)
        bad_line(path, lineno, "a face needs at least 3 corners");
    } else if (word(&s, "vt") || word(&s, "o") || word(&s, "g") || word(&s, "s")
        || word(&s, "usemtl") || word(&s, "mtllib")) {
      continue; /* not needed: the material comes from the scene description */
    } else {
      bad_line(path, lineno, "unknown OBJ statement (read: v, vn, f; ignored: vt, o, g, s, "
                             "usemtl, mtllib)");
    }
  }
  if (m->nf == 0)
    die("%s has no faces", path);
  if (m->normals == 1 && m->nn != m->nv)
    die("%s has %zu normals for %zu positions (they must pair up)", path, m->nn, m->nv);
}

static void read_scene(const char *path)
{
  const char *slash = strrchr(path, '/');
  size_t dirlen = slash ? (size_t)(slash - path) + 1 : 0;
  int have_image = 0, have_camera = 0, have_light = 0;
  long lineno = 0;
  char *s;
  open_text(path);
  while ((s = next_line(path, &lineno)) != NULL) {
    if (word(&s, "image")) {
      long v[3];
      int i;
      for (i = 0; i < 3; i++) {
        char *end;
        errno = 0;
        v[i] = strtol(s, &end, 10);
        if (end == s || errno == ERANGE || v[i] < 1 || v[i] > 65536)
          bad_line(path, lineno, "image needs WIDTH HEIGHT SPP, each from 1 to 65536");
        s = end;
      }
      if (!at_end(s))
        bad_line(path, lineno, "image needs WIDTH HEIGHT SPP, each from 1 to 65536");
      W.width = (int)v[0], W.height = (int)v[1], W.spp = (int)v[2];
      have_image = 1;
    } else if (word(&s, "camera")) {
      if (!read_floats(&s, 10, W.cam) || !at_end(s) || !(W.cam[9] > 0 && W.cam[9] < 180))
        bad_line(path, lineno, "camera needs 9 coordinates and a fov between 0 and 180");
      have_camera = 1;
    } else if (word(&s, "light")) {
      if (!read_floats(&s, 6, W.light) || !at_end(s))
        bad_line(path, lineno, "light needs 3 coordinates and 3 intensities");
      if (W.light[3] < 0 || W.light[4] < 0 || W.light[5] < 0)
        bad_line(path, lineno, "a light's intensity cannot be negative");
      have_light = 1;
    } else if (word(&s, "mesh")) {
      MeshRef *r;
      size_t n, dl;
      W.meshes = grow(W.meshes, &W.capmeshes, W.nmeshes + 1, sizeof *W.meshes);
      r = &W.meshes[W.nmeshes];
      if (!read_floats(&s, 3, r->rho))
        bad_line(path, lineno, "mesh needs 3 albedos and a file");
      s = skip_space(s);
      n = strcspn(s, "\r\n");
      if (n == 0)
        bad_line(path, lineno, "mesh needs 3 albedos and a file");
      dl = s[0] == '/' ? 0 : dirlen;
      r->file = malloc(dl + n + 1);
      if (!r->file)
        die("out of memory");
      memcpy(r->file, path, dl);
      memcpy(r->file + dl, s, n);
      r->file[dl + n] = '\0';
      W.nmeshes++;
    } else {
      bad_line(path, lineno, "unknown statement (accepted: image, camera, light, mesh)");
    }
  }
  if (!have_image || !have_camera || !have_light || W.nmeshes == 0)
    die("%s needs an image, a camera, a light and at least one mesh", path);
}

/* ---- OSPRay -------------------------------------------------------------------------- */

static void start_device(void)
{
  uint32_t level = OSP_LOG_WARNING;
  int yes = 1;
  OSPError e = ospLoadModule("cpu");
  if (e != OSP_NO_ERROR)
    die("cannot load OSPRay's cpu module (libospray_module_cpu.so): %s", error_name(e));
  W.device = ospNewDevice("cpu");
  if (!W.device)
    die("ospNewDevice(\"cpu\") returned no device");
  ospDeviceSetErrorCallback(W.device, on_error, NULL);
  ospDeviceSetStatusCallback(W.device, on_status, NULL);
  ospDeviceSetParam(W.device, "logLevel", OSP_UINT, &level);
  ospDeviceSetParam(W.device, "warnAsError", OSP_BOOL, &yes);
  ospDeviceCommit(W.device);
  check("starting the cpu device");
  e = ospDeviceGetLastErrorCode(W.device);
  if (e != OSP_NO_ERROR)
    die("the cpu device did not start (%s): %s", error_name(e), ospDeviceGetLastErrorMsg(W.device));
  ospSetCurrentDevice(W.device);
  check("making the cpu device current");
  /* The first material costs about 0.1 s of start-up (tables that OSPRay 3.2 computes while
   * any material lives): paid here, it is counted in "init", not in the scene's load. */
  W.first_material = need(ospNewMaterial("obj"), "creating a first material");
}

/* An OSPRay-owned copy of `count` items of `type` (so that the caller may free `src`). */
static OSPData copy_data(const void *src, OSPDataType type, size_t count, const char *what)
{
  OSPData shared = need(ospNewSharedData1D(src, type, count), what);
  OSPData owned = ospNewData1D(type, count);
  if (owned)
    ospCopyData1D(shared, owned, 0);
  ospRelease(shared);
  need(owned, what);
  ospCommit(owned);
  check(what);
  return owned;
}

/* Sets data parameter `name` of `obj` to a copy of the array (the handle is released). */
static void set_array(OSPObject obj, const char *name, const void *src, OSPDataType type,
    size_t count, const char *what)
{
  OSPData d = copy_data(src, type, count, what);
  ospSetObject(obj, name, d);
  ospRelease(d);
  check(what);
}

/* Creates the geometry, material and model of every mesh, the group, instance, light and
 * world, the renderer, camera and framebuffer: parameters set, nothing committed. */
static void load(void)
{
  size_t i;
  float *c = W.cam, *l = W.light, peak;
  W.geoms = calloc(W.nmeshes, sizeof *W.geoms);
  W.mats = calloc(W.nmeshes, sizeof *W.mats);
  W.models = calloc(W.nmeshes, sizeof *W.models);
  if (!W.geoms || !W.mats || !W.models)
    die("out of memory");
  for (i = 0; i < W.nmeshes; i++) {
    const MeshRef *r = &W.meshes[i];
    read_obj(r->file);
    W.geoms[i] = ospNewGeometry("mesh");
    W.mats[i] = ospNewMaterial("obj");
    W.nobjects = i + 1; /* from here on release_all frees them */
    need(W.geoms[i], "creating a mesh geometry");
    need(W.mats[i], "creating an obj material");
    set_array(W.geoms[i], "vertex.position", W.mesh.v, OSP_VEC3F, W.mesh.nv, r->file);
    if (W.mesh.normals == 1)
      set_array(W.geoms[i], "vertex.normal", W.mesh.n, OSP_VEC3F, W.mesh.nn, r->file);
    set_array(W.geoms[i], "index", W.mesh.f, OSP_VEC3UI, W.mesh.nf, r->file);
    free_mesh();
    ospSetVec3f(W.mats[i], "kd", r->rho[0], r->rho[1], r->rho[2]);
    ospSetVec3f(W.mats[i], "ks", 0.f, 0.f, 0.f);
    ospSetFloat(W.mats[i], "d", 1.f);
    W.models[i] = need(ospNewGeometricModel(W.geoms[i]), "creating a geometric model");
    ospSetObject(W.models[i], "material", W.mats[i]);
    check(r->file);
  }
  W.group = need(ospNewGroup(), "creating the group");
  set_array(W.group, "geometry", W.models, OSP_GEOMETRIC_MODEL, W.nmeshes, "listing the models");
  W.instance = need(ospNewInstance(W.group), "creating the instance");

  /* A point light: a sphere of radius 0, intensity in W/sr, not seen by camera rays. */
  W.light_obj = need(ospNewLight("sphere"), "creating the sphere light");
  peak = fmaxf(l[3], fmaxf(l[4], l[5]));
  ospSetVec3f(W.light_obj, "position", l[0], l[1], l[2]);
  ospSetFloat(W.light_obj, "radius", 0.f);
  if (peak > 0)
    ospSetVec3f(W.light_obj, "color", l[3] / peak, l[4] / peak, l[5] / peak);
  ospSetFloat(W.light_obj, "intensity", peak);
  ospSetUInt(W.light_obj, "intensityQuantity", OSP_INTENSITY_QUANTITY_INTENSITY);
  ospSetBool(W.light_obj, "visible", 0);
  check("setting up the light");

  W.world = need(ospNewWorld(), "creating the world");
  ospSetObjectAsData(W.world, "instance", OSP_INSTANCE, W.instance);
  ospSetObjectAsData(W.world, "light", OSP_LIGHT, W.light_obj);
  check("setting up the world");

  W.renderer = need(ospNewRenderer("scivis"), "creating the scivis renderer");
  ospSetInt(W.renderer, "pixelSamples", W.spp);
  ospSetBool(W.renderer, "shadows", 1);
  ospSetInt(W.renderer, "aoSamples", 0);
  ospSetBool(W.renderer, "visibleLights", 0);
  /* Not 0: an opaque hit leaves a transmission of 0, and with a threshold of 0 SciVis would
   * go on through every layer behind it. 1e-6 drops nothing a float image can show. */
  ospSetFloat(W.renderer, "minContribution", 1e-6f);
  ospSetUInt(W.renderer, "pixelFilter", OSP_PIXELFILTER_BOX);
  ospSetVec4f(W.renderer, "backgroundColor", 0.f, 0.f, 0.f, 0.f);
  check("setting up the renderer");

  W.camera = need(ospNewCamera("perspective"), "creating the perspective camera");
  ospSetVec3f(W.camera, "position", c[0], c[1], c[2]);
  ospSetVec3f(W.camera, "direction", c[3] - c[0], c[4] - c[1], c[5] - c[2]);
  ospSetVec3f(W.camera, "up", c[6], c[7], c[8]);
  ospSetFloat(W.camera, "fovy", c[9]);
  ospSetFloat(W.camera, "aspect", (float)W.width / (float)W.height);
  check("setting up the camera");

  /* RGBA32F, colour only: no accumulation buffer, so a frame is exactly SPP samples. */
  W.fb = need(ospNewFrameBuffer(W.width, W.height, OSP_FB_RGBA32F, OSP_FB_COLOR),
      "creating the framebuffer");
}

/* Commits everything, leaves first: the group's commit builds the BVH of the meshes, the
 * world's the BVH over the instance. */
static void commit(void)
{
  size_t i;
  for (i = 0; i < W.nobjects; i++) {
    ospCommit(W.geoms[i]);
    ospCommit(W.mats[i]);
    ospCommit(W.models[i]);
    check(W.meshes[i].file);
  }
  ospCommit(W.group);
  check("committing the group (building its BVH)");
  ospCommit(W.instance);
  ospCommit(W.light_obj);
  ospCommit(W.world);
  check("committing the world");
  ospCommit(W.renderer);
  check("committing the renderer");
  ospCommit(W.camera);
  check("committing the camera");
  ospCommit(W.fb);
  check("committing the framebuffer");
}

/* Renders one frame; returns the seconds of ospRenderFrame + ospWait. */
static double render(void)
{
  double t = now();
  OSPFuture f = ospRenderFrame(W.fb, W.renderer, W.camera, W.world);
  if (f)
    ospWait(f, OSP_TASK_FINISHED);
  t = now() - t;
  ospRelease(f);
  need(f, "rendering a frame");
  return t;
}

static void write_pfm(const char *path)
{
  const float *px;
  float *row;
  FILE *fp;
  int x, y, ok = 1;
  px = ospMapFrameBuffer(W.fb, OSP_FB_COLOR);
  need((void *)(uintptr_t)px, "mapping the framebuffer");
  row = malloc(3 * sizeof *row * (size_t)W.width);
  fp = fopen(path, "wb");
  if (!row || !fp) {
    int err = errno;
    ospUnmapFrameBuffer(px, W.fb);
    free(row);
    if (fp)
      fclose(fp);
    die("cannot write %s: %s", path, strerror(err));
  }
  /* Little-endian floats (a negative scale), rows bottom to top as OSPRay stores them. */
  ok = fprintf(fp, "PF\n%d %d\n-1.0\n", W.width, W.height) > 0;
  for (y = 0; y < W.height && ok; y++) {
    const float *in = px + 4 * (size_t)W.width * (size_t)y;
    for (x = 0; x < W.width; x++) {
      row[3 * x] = in[4 * x], row[3 * x + 1] = in[4 * x + 1], row[3 * x + 2] = in[4 * x + 2];
    }
    ok = fwrite(row, 3 * sizeof *row, (size_t)W.width, fp) == (size_t)W.width;
  }
  ospUnmapFrameBuffer(px, W.fb);
  free(row);
  if (fclose(fp) != 0)
    ok = 0;
  check("reading the framebuffer");
  if (!ok)
    die("cannot write %s: %s", path, strerror(errno));
}

int main(int argc, char **argv)
{
  double t0, t_init, t_load, t_commit, t_first;
  char *req = NULL;
  size_t reqcap = 0;
  {
    const uint16_t one = 1;
    if (*(const uint8_t *)&one != 1)
      die("this worker writes little-endian PFM files and needs a little-endian machine");
  }
  if (argc != 3) {
    fprintf(stderr, "usage: %s SCENE IMAGE.pfm (see the top of ospray-worker.c)\n",
        argc > 0 ? argv[0] : "ospray-worker");
    return 2;
  }
  W.mesh.normals = -1;
  t0 = now();
  start_device();
  t_init = now() - t0;
  t0 = now();
  read_scene(argv[1]);
  load();
  t_load = now() - t0;
  t0 = now();
  commit();
  t_commit = now() - t0;
  t_first = render();
  write_pfm(argv[2]);
  printf("{\"init\": %.6f, \"load\": %.6f, \"commit\": %.6f, \"first\": %.6f, "
         "\"version\": \"%d.%d.%d\"}\n",
      t_init, t_load, t_commit, t_first,
      (int)ospDeviceGetProperty(W.device, OSP_DEVICE_VERSION_MAJOR),
      (int)ospDeviceGetProperty(W.device, OSP_DEVICE_VERSION_MINOR),
      (int)ospDeviceGetProperty(W.device, OSP_DEVICE_VERSION_PATCH));
  fflush(stdout);
  while (getline(&req, &reqcap, stdin) != -1) {
    req[strcspn(req, "\r\n")] = '\0';
    if (!strcmp(req, "render")) {
      printf("{\"render\": %.6f}\n", render());
      fflush(stdout);
    } else if (!strcmp(req, "quit")) {
      break;
    } else {
      fprintf(stderr, "ospray-worker: error: unknown request \"%.40s\" (accepted: render, "
                      "quit)\n", req);
      free(req);
      release_all();
      return 1;
    }
  }
  free(req);
  release_all();
  return 0;
}
