#define _POSIX_C_SOURCE 200809L /* fileno */
/* State files: beds and checkpoints are one format. Everything that determines the future of
 * a run is saved bit for bit, the pair list in its order included, so a run continued from a
 * file gives exactly the numbers of a run that never stopped.
 *
 * Layout (little endian): "CRATERST", u32 version, then length-prefixed blocks, and a final
 * FNV-1a 64 checksum of all bytes before it. The particle and pair arrays are the blocks of
 * their field tables (state.c), in table order, particles each after a block with its name;
 * a field a version did not have yet (its `since`) is zero when that version is loaded. A
 * sparse field (multi-rate's levels and kicks, version 5) is two blocks, the indices of its
 * non-zero elements and those elements; a file whose sparse fields are all zero leaves them
 * out and is version 4, byte for byte what a build before them wrote. */
#include "engine/statefile.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "engine/hammer.h"
#include "engine/multirate.h"
#include "engine/neighbor.h"

#define STATE_MAGIC "CRATERST"
/* the newest version; a file without multi-rate kicks is written as version 4, byte for byte
 * what a build before them wrote, so beds and single-rate checkpoints stay shared between them */
#define STATE_VERSION 5u
#define STATE_VERSION_SINGLE_RATE 4u

typedef struct hammer_scalars {
  int64_t active, pebbles, contacts;
  double x[3], v[3], q[4], angular_momentum[3], w[3], f[3], t[3], particle_force_z, elastic;
} hammer_scalars;

typedef struct writer {
  FILE *fp;
  uint64_t hash;
  int failed;
} writer;

static void put(writer *w, const void *data, size_t n) {
  if (n == 0) return;
  w->hash = crater_fnv64(w->hash, data, n);
  if (fwrite(data, 1, n, w->fp) != n) w->failed = 1;
}

static void put_block(writer *w, const void *data, size_t n) {
  uint64_t len = n;
  put(w, &len, sizeof len);
  put(w, data, n);
}

/* A field's block; an array the state does not hold (NULL: one only some models need, as
 * rolling resistance's) is written as the zeros it stands for, so the file is the same either way. */
static void put_field(writer *w, const void *data, size_t n) {
  if (data || n == 0) {
    put_block(w, data, n);
    return;
  }
  static const unsigned char zeros[4096];
  uint64_t len = n;
  put(w, &len, sizeof len);
  for (size_t done = 0; done < n; done += sizeof zeros) put(w, zeros, n - done < sizeof zeros ? n - done : sizeof zeros);
}

/* The hammer's contacts as one block of crater_hammer_contact records, each written from a
 * zeroed copy: the struct's padding is never set, and would carry whatever the stack held
 * into the file, so that two runs with the same numbers wrote different bytes. */
static void put_contacts(writer *w, const crater_hammer_contact_list *contacts) {
  uint64_t len = contacts->count * sizeof(crater_hammer_contact);
  put(w, &len, sizeof len);
  for (size_t k = 0; k < contacts->count; k++) {
    const crater_hammer_contact *from = &contacts->data[k];
    crater_hammer_contact c;
    memset(&c, 0, sizeof c);
    c.particle_id = from->particle_id, c.pebble = from->pebble, c.dmax = from->dmax;
    memcpy(c.shear, from->shear, sizeof c.shear), memcpy(c.roll, from->roll, sizeof c.roll);
    put(w, &c, sizeof c);
  }
}

typedef struct reader {
  const unsigned char *data;
  size_t size, pos;
  int failed;
} reader;

static const void *get(reader *r, size_t n) {
  if (r->failed || r->size - r->pos < n) {
    r->failed = 1;
    return NULL;
  }
  const void *p = r->data + r->pos;
  r->pos += n;
  return p;
}

/* Returns a pointer to the block's bytes and its length. */
static const void *get_block(reader *r, size_t *n) {
  /* blocks follow each other without padding: read the length through memcpy, not a cast */
  const void *at = get(r, sizeof(uint64_t));
  if (!at) return NULL;
  uint64_t len;
  memcpy(&len, at, sizeof len);
  *n = (size_t)len;
  return get(r, *n);
}

/* A block of exactly n bytes into out; out NULL: an array the state does not hold, whose
 * block is passed over. */
static void get_exact(reader *r, void *out, size_t n) {
  size_t got = 0;
  const void *p = get_block(r, &got);
  if (!p || got != n) {
    r->failed = 1;
    return;
  }
  if (out) memcpy(out, p, n);
}

typedef struct scalars {
  double time, dt, max_drift2, max_radius;
  int64_t step, need_rebuild, energy_started, rebuilds, next_id, particles, pairs;
  double step_energy[8];
  crater_energy energy;
} scalars;

static int64_t pebbles_of(const crater_state *state) { return state->hammer_pebbles; }

/* Whether element i of a sparse field of es bytes is non-zero. */
static int element_set(const char *data, int64_t i, size_t es) {
  for (size_t b = 0; b < es; b++)
    if (data[(size_t)i * es + b]) return 1;
  return 0;
}

/* Whether any sparse field (the kicks of multi-rate stepping) has a non-zero element. */
static int has_sparse(const crater_particles *p) {
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    if (f->kind != CRATER_FIELD_SPARSE) continue;
    const char *data = *crater_field_data((void *)p, f);
    if (!data) continue; /* not held: zero */
    for (int64_t i = 0; i < p->count; i++)
      if (element_set(data, i, f->element_size)) return 1;
  }
  return 0;
}

/* A sparse field: a block of the indices of its non-zero elements (int64), then a block of
 * those elements. */
static void put_sparse(writer *w, const char *data, int64_t count, size_t es) {
  if (!data) count = 0; /* not held: no element set */
  uint64_t set = 0;
  for (int64_t i = 0; i < count; i++) set += (uint64_t)element_set(data, i, es);
  uint64_t len = set * sizeof(int64_t);
  put(w, &len, sizeof len);
  for (int64_t i = 0; i < count; i++)
    if (element_set(data, i, es)) put(w, &i, sizeof i);
  len = set * es;
  put(w, &len, sizeof len);
  for (int64_t i = 0; i < count; i++)
    if (element_set(data, i, es)) put(w, data + (size_t)i * es, es);
}

int crater_state_save(const crater_state *state, const char *path, const char *tag,
                      const void *extra, size_t extra_size, crater_error *err) {
  crater_afile af;
  if (crater_afile_open(&af, path, err)) return -1;
  writer w = {af.fp, CRATER_FNV64_BASIS, 0};
  const int sparse = has_sparse(&state->particles);
  uint32_t version = sparse ? STATE_VERSION : STATE_VERSION_SINGLE_RATE;
  put(&w, STATE_MAGIC, 8);
  put(&w, &version, sizeof version);
  put_block(&w, tag ? tag : "", tag ? strlen(tag) : 0);
  put_block(&w, extra, extra ? extra_size : 0);
  scalars s;
  memset(&s, 0, sizeof s);
  s.time = state->time, s.dt = state->dt, s.max_drift2 = state->max_drift2, s.max_radius = state->max_radius;
  s.step = state->step, s.need_rebuild = state->need_rebuild, s.energy_started = state->energy_started;
  s.rebuilds = state->profile.rebuilds, s.next_id = state->particles.next_id;
  s.particles = state->particles.count, s.pairs = state->pairs.count;
  memcpy(s.step_energy, state->step_energy, sizeof s.step_energy);
  s.energy = state->energy;
  put_block(&w, &s, sizeof s);
  crater_particles *p = (crater_particles *)&state->particles;
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    if (f->since == 0 || f->since > version) continue;
    put_block(&w, f->name, strlen(f->name));
    if (f->kind == CRATER_FIELD_SPARSE) put_sparse(&w, *crater_field_data(p, f), p->count, f->element_size);
    else put_field(&w, *crater_field_data(p, f), (size_t)p->count * f->element_size);
  }
  put_block(&w, p->index_of_id, (size_t)p->next_id * sizeof(int64_t));
  crater_pairs *pr = (crater_pairs *)&state->pairs;
  for (int k = 0; k < crater_pair_field_count; k++) {
    const crater_field *f = &crater_pair_fields[k];
    if (f->since) put_field(&w, *crater_field_data(pr, f), (size_t)pr->count * f->element_size);
  }
  const crater_hammer *h = &state->hammer;
  hammer_scalars hs;
  memset(&hs, 0, sizeof hs);
  hs.active = h->active;
  hs.pebbles = h->pebble_x ? pebbles_of(state) : 0;
  hs.contacts = (int64_t)h->contacts.count;
  memcpy(hs.x, h->x, sizeof hs.x), memcpy(hs.v, h->v, sizeof hs.v), memcpy(hs.q, h->q, sizeof hs.q);
  memcpy(hs.angular_momentum, h->angular_momentum, sizeof hs.angular_momentum);
  memcpy(hs.w, h->w, sizeof hs.w), memcpy(hs.f, h->f, sizeof hs.f), memcpy(hs.t, h->t, sizeof hs.t);
  hs.particle_force_z = h->particle_force_z, hs.elastic = h->elastic;
  put_block(&w, &hs, sizeof hs);
  put_contacts(&w, &h->contacts);
  put_block(&w, h->wall_shear, (size_t)hs.pebbles * 6 * sizeof(double));
  put_block(&w, h->wall_dmax, (size_t)hs.pebbles * 2 * sizeof(double));
  uint64_t hash = w.hash;
  put(&w, &hash, sizeof hash);
  if (w.failed) {
    crater_afile_abort(&af);
    return crater_fail(err, 1, "%s: write failed: %s", path, strerror(errno));
  }
  return crater_afile_commit(&af, err);
}

/* Whether the indices a loaded state holds point inside its arrays: pairs at particles,
 * ids at slots, slots at particles. */
static int indices_valid(const crater_state *state) {
  const crater_particles *p = &state->particles;
  for (int64_t k = 0; k < p->count; k++)
    if (p->id[k] < 0 || p->id[k] >= p->next_id || p->index_of_id[p->id[k]] != k) return 0;
  for (int64_t i = 0; i < p->next_id; i++)
    if (p->index_of_id[i] < -1 || p->index_of_id[i] >= p->count) return 0;
  const crater_pairs *pr = &state->pairs;
  for (int64_t k = 0; k < pr->count; k++)
    if (pr->a[k] < 0 || pr->a[k] >= p->count || pr->b[k] < 0 || pr->b[k] >= p->count) return 0;
  return 1;
}

int crater_state_load(crater_state *state, const crater_model *model, const char *path,
                      char **tag_out, void **extra_out, size_t *extra_size, crater_error *err) {
  FILE *fp = fopen(path, "rb");
  if (!fp) return crater_fail(err, 1, "%s: cannot read: %s", path, strerror(errno));
  /* a folder or a device where a state file should be: ftell would give nonsense sizes */
  struct stat st;
  if (fstat(fileno(fp), &st) != 0 || !S_ISREG(st.st_mode)) {
    fclose(fp);
    return crater_fail(err, 1, "%s: not a regular file (a state file was expected)", path);
  }
  long size = (long)st.st_size;
  unsigned char *data = crater_alloc(size > 0 ? (size_t)size : 1);
  size_t got = size > 0 ? fread(data, 1, (size_t)size, fp) : 0;
  fclose(fp);
  if (size < 24 || got != (size_t)size || memcmp(data, STATE_MAGIC, 8) != 0) {
    free(data);
    return crater_fail(err, 1, "%s: not a crater state file", path);
  }
  uint64_t hash, stored;
  hash = crater_fnv64(CRATER_FNV64_BASIS, data, (size_t)size - 8);
  memcpy(&stored, data + size - 8, 8);
  uint32_t version;
  memcpy(&version, data + 8, 4);
  /* version 2 lacks the sibling reference overlaps (zero in every bed and in every run before
   * them), versions 2 and 3 the rolling moments (zero without rolling resistance), versions 2
   * to 4 the multi-rate kicks (zero in a single-rate run, which still writes version 4), so
   * cached beds and checkpoints of those versions stay usable */
  if (hash != stored || version < 2u || version > STATE_VERSION) {
    free(data);
    return crater_fail(err, 1, "%s: %s", path, hash != stored ? "damaged (checksum mismatch)" : "written by another version of crater");
  }
  reader r = {data, (size_t)size - 8, 12, 0};
  size_t n;
  const char *tag = get_block(&r, &n);
  if (tag_out && tag) {
    *tag_out = crater_alloc(n + 1);
    memcpy(*tag_out, tag, n);
    (*tag_out)[n] = 0;
  }
  const void *extra = get_block(&r, &n);
  if (extra_out && extra) {
    *extra_out = crater_alloc(n ? n : 1);
    memcpy(*extra_out, extra, n);
    if (extra_size) *extra_size = n;
  }
  scalars s;
  get_exact(&r, &s, sizeof s);
  if (r.failed) goto bad;
  /* every counted element takes bytes of the file: a count beyond its size is damage (the
   * checksum catches accidents, not a forged file), and would ask for absurd memory */
  if (s.particles < 0 || s.next_id < s.particles || s.pairs < 0 || (uint64_t)s.next_id > (uint64_t)size ||
      (uint64_t)s.pairs > (uint64_t)size)
    goto bad;

  crater_state_free(state);
  crater_state_init(state);
  crater_state_hold(state, crater_model_holds(model));
  crater_particles *p = &state->particles;
  crater_particles_reserve(p, s.particles > 0 ? s.particles : 1);
  p->count = s.particles;
  for (int k = 0; k < crater_particle_field_count; k++) {
    const crater_field *f = &crater_particle_fields[k];
    void *data = *crater_field_data(p, f);
    if (f->since == 0 || version < f->since) {
      if (data) memset(data, 0, (size_t)p->count * f->element_size);
      continue;
    }
    const char *name = get_block(&r, &n);
    if (!name || n != strlen(f->name) || memcmp(name, f->name, n) != 0) goto bad;
    if (f->kind != CRATER_FIELD_SPARSE) {
      get_exact(&r, data, (size_t)p->count * f->element_size);
      continue;
    }
    /* the non-zero elements at their indices, the rest zero */
    size_t ni, ne, es = f->element_size;
    const unsigned char *at = get_block(&r, &ni), *values = get_block(&r, &ne);
    if (!at || !values || ni % sizeof(int64_t) != 0 || ne != ni / sizeof(int64_t) * es) goto bad;
    if (!data) continue; /* not held: a single-rate model has no use for the kicks */
    memset(data, 0, (size_t)p->count * es);
    for (size_t m = 0; m < ni / sizeof(int64_t); m++) {
      int64_t i;
      memcpy(&i, at + m * sizeof i, sizeof i);
      if (i < 0 || i >= p->count) goto bad;
      memcpy((char *)data + (size_t)i * es, values + m * es, es);
    }
  }
  p->next_id = s.next_id;
  p->id_capacity = s.next_id > 0 ? s.next_id : 1;
  p->index_of_id = crater_alloc((size_t)p->id_capacity * sizeof(int64_t));
  get_exact(&r, p->index_of_id, (size_t)s.next_id * sizeof(int64_t));

  crater_pairs *pr = &state->pairs;
  int64_t np = s.pairs;
  crater_pairs_reserve(pr, np > 0 ? np : 1);
  pr->count = np;
  for (int k = 0; k < crater_pair_field_count; k++) {
    const crater_field *f = &crater_pair_fields[k];
    void *data = *crater_field_data(pr, f);
    if (f->since == 0 || version < f->since) {
      if (data) memset(data, 0, (size_t)np * f->element_size);
    } else {
      get_exact(&r, data, (size_t)np * f->element_size);
    }
  }
  hammer_scalars hs;
  get_exact(&r, &hs, sizeof hs);
  if (r.failed || hs.pebbles < 0 || hs.contacts < 0 || (uint64_t)hs.contacts > (uint64_t)size ||
      (uint64_t)hs.pebbles > (uint64_t)size)
    goto bad;
  if (!indices_valid(state)) goto bad;
  if (hs.pebbles > 0) {
    if (hs.pebbles != model->hammer.pebbles) {
      free(data);
      return crater_fail(err, 1, "%s: saved with a hammer of %lld pebbles, the scene has %d", path,
                         (long long)hs.pebbles, model->hammer.pebbles);
    }
    crater_hammer *h = &state->hammer;
    state->hammer_pebbles = hs.pebbles;
    h->pebble_x = crater_calloc((size_t)hs.pebbles * 3, sizeof(double));
    h->wall_shear = crater_calloc((size_t)hs.pebbles * 6, sizeof(double));
    h->wall_dmax = crater_calloc((size_t)hs.pebbles * 2, sizeof(double));
    h->active = (int)hs.active;
    memcpy(h->x, hs.x, sizeof hs.x), memcpy(h->v, hs.v, sizeof hs.v), memcpy(h->q, hs.q, sizeof hs.q);
    memcpy(h->angular_momentum, hs.angular_momentum, sizeof hs.angular_momentum);
    memcpy(h->w, hs.w, sizeof hs.w), memcpy(h->f, hs.f, sizeof hs.f), memcpy(h->t, hs.t, sizeof hs.t);
    h->particle_force_z = hs.particle_force_z, h->elastic = hs.elastic;
    crater_array_reserve(h->contacts, (size_t)hs.contacts + 1);
    h->contacts.count = (size_t)hs.contacts;
    if (version >= 4u) {
      get_exact(&r, h->contacts.data, (size_t)hs.contacts * sizeof(crater_hammer_contact));
    } else { /* before the rolling moment */
      typedef struct { int64_t particle_id; int32_t pebble; double shear[3], dmax; } contact_v3;
      const unsigned char *old = get_block(&r, &n);
      if (!old || n != (size_t)hs.contacts * sizeof(contact_v3)) goto bad;
      for (int64_t k = 0; k < hs.contacts; k++) {
        contact_v3 c;
        memcpy(&c, old + (size_t)k * sizeof c, sizeof c);
        crater_hammer_contact *to = &h->contacts.data[k];
        memset(to, 0, sizeof *to);
        to->particle_id = c.particle_id, to->pebble = c.pebble, to->dmax = c.dmax;
        memcpy(to->shear, c.shear, sizeof to->shear);
      }
    }
    get_exact(&r, h->wall_shear, (size_t)hs.pebbles * 6 * sizeof(double));
    get_exact(&r, h->wall_dmax, (size_t)hs.pebbles * 2 * sizeof(double));
    for (size_t k = 0; k < h->contacts.count && !r.failed; k++) {
      const crater_hammer_contact *c = &h->contacts.data[k];
      if (c->pebble < 0 || c->pebble >= hs.pebbles || c->particle_id < 0 || c->particle_id >= p->next_id) r.failed = 1;
    }
    if (r.failed) goto bad;
    crater_hammer_update_pebbles(state, model);
  } else {
    get_block(&r, &n), get_block(&r, &n), get_block(&r, &n);
  }
  if (r.failed) goto bad;
  free(data);

  state->time = s.time, state->dt = s.dt, state->max_drift2 = s.max_drift2, state->max_radius = s.max_radius;
  state->step = s.step, state->need_rebuild = (int)s.need_rebuild, state->energy_started = (int)s.energy_started;
  state->profile.rebuilds = s.rebuilds;
  memcpy(state->step_energy, s.step_energy, sizeof s.step_energy);
  state->energy = s.energy;
  crater_neighbor_restore(state, model);
  crater_levels_loaded(state);
  return 0;
bad:
  free(data);
  return crater_fail(err, 1, "%s: truncated or malformed state file", path);
}
