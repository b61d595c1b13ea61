// SPDX-License-Identifier: GPL-3.0-or-later
// Flamenco 3 job type "Strata Render": renders a Strata artifact's aging series (a range of
// epochs) with Strata's native layer-view renderer, one image per epoch, split into tasks of a
// few epochs each; optionally exports the transparent print of every epoch too.
//
// Install: copy this file into the Flamenco Manager's `scripts/` folder and restart the Manager.
// Workers need Blender 4.2+ with the Strata extension: set "Strata zip" to the zip on shared
// storage and every task installs it first (Blender's own `--command extension install-file`,
// which replaces an installed copy), or install it once per worker yourself.
// Each task runs `blender -t THREADS --command strata render FILE --epoch A..B ...`; its exit
// status fails or passes the task (1: failed, 64: bad arguments), and `--progress json` puts one
// JSON object per output in the task log. See docs/farm.md.

const JOB_TYPE = {
  label: "Strata Render",
  description: "Render a Strata artifact's epochs (its aging series), one image per epoch",
  settings: [
    { key: "blendfile", type: "string", subtype: "file_path", required: true,
      eval: "bpy.data.filepath", description: "The .blend file (on storage every worker sees)" },
    { key: "scene", type: "string", default: "", eval: "bpy.context.scene.name",
      description: "Scene to render (empty: the file's active scene)" },
    { key: "camera", type: "string", default: "",
      description: "Camera object to render from (empty: the scene camera)" },
    { key: "epoch_first", type: "float", required: true, default: 0.0, description: "First epoch" },
    { key: "epoch_last", type: "float", required: true, default: 0.0, description: "Last epoch" },
    { key: "epoch_step", type: "float", required: true, default: 1.0, description: "Epochs between two images" },
    { key: "chunk_size", type: "int32", default: 4, description: "Epochs per task" },
    { key: "render_output", type: "string", subtype: "file_path", required: true,
      default: "//strata/epoch_####.png",
      description: "Image per epoch (.png or .exr); '#' becomes the epoch, zero-padded" },
    { key: "width", type: "int32", default: 0, description: "Pixels (0: the scene's resolution)" },
    { key: "height", type: "int32", default: 0, description: "Pixels (0: the scene's resolution)" },
    { key: "export_folder", type: "string", subtype: "dir_path", default: "",
      description: "Also export the transparent print of each epoch into this folder ('#': the epoch)" },
    { key: "threads", type: "int32", default: 0,
      description: "CPU threads per task (0: all of the worker's); lower it to run several workers per node" },
    { key: "strata_zip", type: "string", subtype: "file_path", default: "",
      description: "Strata extension zip that each task installs first (empty: installed already)" },
  ],
};

function compileJob(job) {
  const s = job.settings;
  if (!(s.epoch_step > 0)) throw "Epoch Step must be above 0";
  if (s.epoch_last < s.epoch_first) throw "Last Epoch comes before First Epoch";
  const count = Math.floor((s.epoch_last - s.epoch_first) / s.epoch_step + 1e-9) + 1;
  const size = Math.max(1, s.chunk_size);
  const blender = "{blender}"; // the Manager's two-way variable for the Blender executable

  const common = [];
  if (s.scene) common.push("--scene", s.scene);
  if (s.threads > 0) common.push("--threads", String(s.threads));
  common.push("--epoch-step", String(s.epoch_step), "--progress", "json");

  for (let start = 0; start < count; start += size) {
    const first = s.epoch_first + start * s.epoch_step;
    const last = s.epoch_first + (Math.min(start + size, count) - 1) * s.epoch_step;
    const epochs = `${first}..${last}`;
    const task = author.Task(`strata-epochs-${first}-${last}`, "blender");
    if (s.strata_zip) {
      task.addCommand(author.Command("exec", {
        exe: blender,
        args: ["--command", "extension", "install-file", "--repo", "user_default", "--enable", s.strata_zip],
      }));
    }
    const render = ["--command", "strata", "render", s.blendfile, "--epoch", epochs,
                    "--output", s.render_output].concat(common);
    if (s.camera) render.push("--camera", s.camera);
    if (s.width > 0) render.push("--width", String(s.width));
    if (s.height > 0) render.push("--height", String(s.height));
    task.addCommand(author.Command("exec", { exe: blender, args: render }));
    if (s.export_folder) {
      task.addCommand(author.Command("exec", {
        exe: blender,
        args: ["--command", "strata", "export", s.blendfile, "--epoch", epochs,
               "--directory", s.export_folder].concat(common),
      }));
    }
    job.addTask(task);
  }
}
