// SPDX-License-Identifier: Apache-2.0
/* strainflow plugin ABI.
 *
 * This is the only contract between the host and a plugin shared object. It is
 * plain C: no C++ type, no Eigen type and no exception crosses it. A plugin
 * exports exactly one symbol, SF_DESCRIPTOR_SYMBOL, a function returning a
 * pointer to a static sf_plugin_descriptor.
 *
 * Versioning (GStreamer-style): the host accepts a plugin whose abi_major
 * equals SF_ABI_MAJOR and whose abi_minor is <= SF_ABI_MINOR, and plugins
 * of major 1 (minor <= 6) where the robot has a 1.x form. Minor versions
 * only append fields (the descriptor's struct_size tells the host how much
 * of it the plugin knows about) or use reserved slots, so a plugin built for
 * an older minor keeps loading. docs/architecture.md lists what each minor
 * added.
 *
 * Lifecycle, owned by the host (ros2_control-style):
 *   create -> io -> bind -> start -> (read | process)* -> stop -> [start ...]
 *   -> destroy
 * create may fail (returns NULL and writes a message); the hot path (read,
 * process) returns status codes and never allocates after start.
 */
#ifndef STRAINFLOW_ABI_H
#define STRAINFLOW_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SF_ABI_MAJOR 2
#define SF_ABI_MINOR                                                 \
  3 /* 1.1: sf_binding carries the graph and robot texts;            \
       1.2: sf_io.decimation, maps as flagged strings;               \
       1.3: structured values (lists, maps) through create_values,   \
            SF_PARAM_LIST and SF_PARAM_MAP types, sf_error_sink.key; \
       1.4: sf_binding.host: the run's per-node statistics;          \
       1.5: sf_plugin_descriptor.hints (scheduling);                 \
       1.6: typed parameters (sf_param) through create_typed;        \
       2.0: the robot as data (<strainflow/robot.h>) for any serial  \
            arm. The host still loads 1.x plugins, handing them the  \
            1.x robot where the arm has one, and refuses them with   \
            what to rebuild where not;                               \
       2.1: sf_plugin_descriptor.counters, the node's own            \
            statistics in the summary and --stats-json;              \
       2.2: sf_robot.up, world_frame, eecp_frame (reserved slots):   \
            which way is up and the tf frames' names;                \
       2.3: sf_flexible_link.beam and kg_per_m, sf_joint's limits    \
            and child link's mass (appended): a beam along any axis  \
            of its link, the URDF's masses and limits. */
/* The oldest major the host still loads (see SF_ABI_MAJOR's 2.0). */
#define SF_ABI_MAJOR_OLDEST 1

/* The one symbol every plugin exports. */
#define SF_DESCRIPTOR_SYMBOL "sf_get_plugin_descriptor"

/* Status codes returned by every hot-path call. Negative is failure. */
enum {
  SF_OK = 0,
  SF_END = 1,    /* driver: no more data (end of file, --scans reached) */
  SF_ERROR = -1, /* failure; the message is in sf_error_sink */
  SF_EINVAL = -2,
};

typedef enum sf_kind {
  SF_KIND_DRIVER = 1, /* produces scans: read() */
  SF_KIND_STAGE = 2,  /* transforms a block in place: process() */
  SF_KIND_SINK = 3    /* consumes blocks read-only: process() */
} sf_kind;

typedef enum sf_param_type {
  SF_PARAM_BOOL = 1,
  SF_PARAM_INT = 2,
  SF_PARAM_DOUBLE = 3,
  SF_PARAM_STRING = 4,
  SF_PARAM_ENUM = 5, /* one of `choices`, a '|'-separated list */
  SF_PARAM_LIST = 6, /* ABI >= 1.3: a list of names; the graph gives a YAML list (or one
                        string, split at commas); create_values receives SF_VALUE_LIST */
  SF_PARAM_MAP = 7   /* ABI >= 1.3: a map of named entries, each a scalar or a map of
                        scalars; create_values receives SF_VALUE_MAP */
} sf_param_type;

/* Parameter flags. */
#define SF_PARAM_REQUIRED 0x1u
#define SF_PARAM_HAS_RANGE 0x2u /* min/max are meaningful */
#define SF_PARAM_ALLOW_MAX 0x4u /* numeric parameter also accepts "max" */
#define SF_PARAM_INPUT_FILE                                \
  0x8u /* string naming a file to read: a relative path in \
          the graph file is resolved against the graph's   \
          folder (from --set, against the working folder); \
          the host refuses one that is not a regular file */
#define SF_PARAM_OUTPUT_FILE                             \
  0x20u /* ABI >= 1.3, string naming a file to create or \
           truncate: the host refuses a path that exists \
           and is not a regular file (a FIFO, a folder) */
#define SF_PARAM_MAP_V12                                             \
  0x10u /* ABI 1.2's map, a flag on SF_PARAM_STRING: the graph gives \
           a map as for SF_PARAM_MAP, and create() receives it as    \
           text, one line per entry, "name\tkey=value\tkey=value"    \
           (a scalar entry: "name\t=value"). Still accepted from     \
           plugins built for 1.2; new plugins use SF_PARAM_MAP. */

typedef struct sf_param_desc {
  const char* name;
  sf_param_type type;
  const char* unit;          /* SI unit, "" if none */
  const char* default_value; /* as YAML text; NULL if required */
  double min, max;           /* inclusive, with SF_PARAM_HAS_RANGE */
  const char* choices;       /* SF_PARAM_ENUM: "a|b|c" */
  const char* doc;           /* one line */
  uint32_t flags;
} sf_param_desc;

/* A parameter value handed to create(): always text, already validated by
 * the host against the schema (type, range, choices). A list is joined with
 * commas, a map flattened as SF_PARAM_MAP_V12 says. */
typedef struct sf_kv {
  const char* key;
  const char* value;
} sf_kv;

/* ABI >= 1.3: a parameter's value as the graph gave it, handed to
 * create_values() beside the text. Valid during the call: copy what you keep. */
typedef enum sf_value_kind {
  SF_VALUE_SCALAR = 1, /* `text`: the validated, normalised value */
  SF_VALUE_LIST = 2,   /* `n` items */
  SF_VALUE_MAP = 3     /* `n` items, each under keys[i], in the graph's order */
} sf_value_kind;

typedef struct sf_value {
  sf_value_kind kind;
  const char* text;             /* SF_VALUE_SCALAR; "" otherwise */
  uint32_t n;                   /* SF_VALUE_LIST, SF_VALUE_MAP: item count */
  const struct sf_value* items; /* the items */
  const char* const* keys;      /* SF_VALUE_MAP: each item's key */
} sf_value;

/* ABI >= 1.6: a parameter as the host parsed and checked it, handed to
 * create_typed(): a number as the number the host read (the text is for
 * messages), so a plugin never parses it again. The typed fields hold the
 * value where `flags` says so; elsewhere only the text does (a string
 * parameter, or "max"). Valid during the call: copy what you keep. */
#define SF_TYPED_NUMBER 0x1u  /* `number` holds it (SF_PARAM_DOUBLE, SF_PARAM_INT) */
#define SF_TYPED_INTEGER 0x2u /* `integer` holds it (SF_PARAM_INT, or a double with an integer's text) */
#define SF_TYPED_BOOL 0x4u    /* `integer` holds it, 0 or 1 (SF_PARAM_BOOL) */
#define SF_TYPED_MAX 0x8u     /* the graph said "max" (SF_PARAM_ALLOW_MAX) */

typedef struct sf_param {
  const char* key;
  const char* text; /* the value as create() receives it: normalised, validated */
  sf_value value;   /* its structure, as create_values() receives it */
  uint32_t flags;   /* SF_TYPED_* */
  double number;
  int64_t integer;
} sf_param;

/* The robot every plugin's create() receives. What it holds is the domain
 * floor's business, not the engine's: <strainflow/robot.h> defines it
 * (ABI 2.x); the engine only carries the pointer. */
typedef struct sf_robot sf_robot;

/* A block of scans. Column-major: channel c of scan i is
 * data[c * capacity + i], so one channel is contiguous across scans.
 * seq and t_ns are written by the driver only. Flag words are per node:
 * a node ORs its quality bits into flags[flag_col * capacity + i]; what a
 * scan "carries" is the OR of the flag columns on its path. */
typedef struct sf_block {
  uint32_t n;        /* scans filled */
  uint32_t capacity; /* column stride in scans (>= the graph's block_size) */
  double* data;      /* n_columns * capacity */
  uint64_t* seq;     /* per scan sequence number */
  int64_t* t_ns;     /* per scan acquisition time, CLOCK_MONOTONIC ns */
  uint32_t* flags;   /* n_flag_columns * capacity */
  void* reserved[4];
} sf_block;

/* Per-scan quality flag bits. */
#define SF_FLAG_SATURATED 0x1u
#define SF_FLAG_NAN 0x2u
#define SF_FLAG_RANGE 0x4u
#define SF_FLAG_GAP_BEFORE 0x8u   /* the driver lost scans just before this one */
#define SF_FLAG_JOINT_LIMIT 0x10u /* ABI 2.3: a joint reads outside its URDF limits (the chain stage) */

/* ABI >= 1.4: the run's statistics, per node, as the summary table and
 * --stats-json report them, for a sink that shows or exports them (the
 * view sink's table and /metrics). */
#define SF_LAT_BUCKETS                                            \
  24 /* lat_below[k]: scans with latency < 2^(10+k) ns, k = 0..23 \
        (1.024 us .. 8.6 s), cumulative, exact */

typedef struct sf_node_stats {
  const char* name;   /* the node's name in the graph; valid until destroy() */
  const char* plugin; /* its plugin */
  const char* kind;   /* "driver", "stage" or "sink" */
  uint64_t scans_in, scans_out, blocks;
  uint64_t dropped_scans, dropped_blocks;          /* evicted from a full `drop` input edge */
  uint64_t queue_depth, queue_hwm, queue_capacity; /* the input edge, in blocks (0 for the driver) */
  uint64_t gap_scans;                              /* sinks: scans the driver lost before they reached the pipeline */
  uint64_t drop_seen;                              /* sinks: scans missing because an edge upstream dropped them */
  uint64_t disorder;                               /* sinks: scans whose sequence number went backwards */
  double busy_fraction;
  uint64_t busy_ns;
  uint64_t lat_count, lat_sum_ns, lat_p50_ns, lat_p99_ns, lat_max_ns; /* from acquisition to done here */
  uint64_t lat_below[SF_LAT_BUCKETS];
  uint64_t reserved[8];
} sf_node_stats;

typedef enum sf_run_state {
  SF_RUN_IDLE = 0,   /* no run yet (validate, the plugin harness) */
  SF_RUN_ACTIVE = 1, /* threads running: counters move */
  SF_RUN_ENDED = 2   /* every node has finished: the counters are final */
} sf_run_state;

typedef struct sf_run_stats {
  uint32_t struct_size;
  sf_run_state state;
  double elapsed_s;
  uint32_t n_nodes; /* how many the run has (may exceed `max`) */
  uint64_t reserved[4];
} sf_run_stats;

typedef struct sf_host {
  uint32_t struct_size; /* sizeof(sf_host) as the host knows it */
  void* ctx;
  /* Fills run (may be NULL) and out[0 .. min(n_nodes, max)), in the
   * graph's topological order, the driver first; returns n_nodes. Any
   * thread may call it, at any time from bind() to destroy(); a relaxed
   * snapshot (a block behind at most), so not for the hot path: it takes a
   * lock and walks every histogram. */
  uint32_t (*node_stats)(void* ctx, sf_run_stats* run, sf_node_stats* out, uint32_t max);
  void* reserved[6];
} sf_host;

/* Where a node's channels live in the block, set once by bind(). */
typedef struct sf_binding {
  uint32_t n_inputs;
  const int32_t* input_cols; /* for each name io() listed as input */
  uint32_t n_outputs;
  const int32_t* output_cols; /* for each name io() listed as output */
  int32_t flag_col;           /* this node's own flag column (-1 for sinks) */
  uint32_t n_visible;         /* every channel upstream of this node */
  const char* const* visible_names;
  const int32_t* visible_cols;
  uint32_t n_visible_flags; /* flag columns on the path, for sinks */
  const int32_t* visible_flag_cols;
  const char* graph_yaml; /* ABI >= 1.1: the graph after --set (provenance for recorders);
                             like robot_yaml, valid during bind(): copy what you keep */
  const char* robot_yaml; /* ABI >= 1.1: the robot file's text (2.0: a sidecar's, its URDF's sha256 after it) */
  const sf_host* host;    /* ABI >= 1.4: the host's services; valid until destroy() */
  void* reserved[1];
} sf_binding;

/* The channels a node reads and writes, known after create(). The arrays
 * are owned by the instance and live until destroy(). An input "*" means
 * "everything visible" (a raw recorder). */
typedef struct sf_io {
  uint32_t n_inputs;
  const char* const* inputs;
  uint32_t n_outputs;
  const char* const* outputs;
  uint32_t decimation; /* ABI >= 1.2, stages: the node keeps one scan in `decimation` (0 or 1:
                          every scan). The host copies the kept scans (by sequence number, on a
                          grid anchored at the run's first scan) into blocks of their own after
                          process(), so blocks shared with other branches are never shortened. */
} sf_io;

/* Written by a failing call; the host provides the buffers. */
typedef struct sf_error_sink {
  char* buf;
  size_t size;
  /* ABI >= 1.3, create_values only: the parameter key path the error is
   * about, relative to the node ("calibration", "channel_map.AI0.unit"), so
   * the host reports it at that key's line. Left empty when the error is
   * about no one key. NULL key means the host gives no room for it. */
  char* key;
  size_t key_size;
} sf_error_sink;

typedef struct sf_instance sf_instance; /* opaque to the host */

typedef struct sf_plugin_descriptor {
  uint32_t abi_major;
  uint32_t abi_minor;
  uint32_t struct_size; /* sizeof(sf_plugin_descriptor) the plugin was built with */
  sf_kind kind;
  const char* name;        /* as used in graphs: "sim", "lagrange" */
  const char* version;     /* the plugin's own version */
  const char* role;        /* "driver" (a live board), "recorded" (a driver of recorded data: the graph
                              allows no drop edge behind it), "filter", "shape", "kinematics",
                              "transform", "sink" */
  const char* description; /* one line */
  const sf_param_desc* params;
  uint32_t n_params;

  sf_instance* (*create)(const sf_kv* params, uint32_t n_params, const sf_robot* robot, sf_error_sink* err);
  void (*destroy)(sf_instance*);
  int (*io)(sf_instance*, sf_io* out, sf_error_sink* err);
  int (*bind)(sf_instance*, const sf_binding*, sf_error_sink* err);
  int (*start)(sf_instance*, sf_error_sink* err);
  int (*stop)(sf_instance*, sf_error_sink* err);
  /* Driver: write up to `max` scans starting at block->n, advance block->n,
   * return SF_OK (possibly with none written), SF_END or an error. Must
   * return within about timeout_ns even when the board is silent. */
  int (*read)(sf_instance*, sf_block*, uint32_t max, int64_t timeout_ns, sf_error_sink* err);
  /* Stage (in place) or sink (read-only): one block. */
  int (*process)(sf_instance*, sf_block*, sf_error_sink* err);
  /* Sinks: make everything written so far durable (end of run). May be NULL. */
  int (*flush)(sf_instance*, sf_error_sink* err);

  /* ABI >= 1.3 (NULL before): create() with every parameter also as a
   * structured value (values[i] belongs to params[i]); the host calls it
   * instead of create() when it is set, with err->key for the key path. */
  sf_instance* (*create_values)(const sf_kv* params, const sf_value* values, uint32_t n_params, const sf_robot* robot,
                                sf_error_sink* err);

  /* ABI >= 1.5 (NULL before: none): what the scheduler should know, a
   * comma-separated list. "io": process() writes files or sockets and may
   * block on them, so `threads: auto` gives the node a thread of its own
   * rather than running it on its producer's. */
  const char* hints;

  /* ABI >= 1.6 (NULL before): create() from typed parameters, in the
   * schema's order; the host calls it instead of create_values() and
   * create() when it is set, with err->key for the key path. */
  sf_instance* (*create_typed)(const sf_param* params, uint32_t n_params, const sf_robot* robot, sf_error_sink* err);

  /* ABI >= 2.1 (NULL: none): the node's own statistics beyond the
   * engine's (a serial board's lines that did not parse, frames with a bad
   * CRC, reopens of its port), which the run's summary and --stats-json
   * report under the node. Writes names[k] (strings the instance owns,
   * valid until destroy()) and values[k] (a relaxed snapshot) for
   * k < min(count, max) and returns the count. Any thread may call it, at
   * any time from create() to destroy(): it takes no lock. */
  uint32_t (*counters)(sf_instance*, const char** names, double* values, uint32_t max);

  void* reserved[4]; /* grow here; must be NULL */
} sf_plugin_descriptor;

typedef const sf_plugin_descriptor* (*sf_descriptor_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* STRAINFLOW_ABI_H */
