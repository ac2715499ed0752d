// Flamenco 3 custom job type: the two steps of farm/ocean_bake_render.yaml.
// Copy into the Manager's scripts/ folder (job type "ocean-bake-render"); workers need a
// Blender 4.2+ with the ocean_gerstner extension installed ({blender} is the Manager's
// blender variable).

const JOB_TYPE = {
  label: "Ocean Bake + Render",
  description: "Bake ocean_gerstner oceans in chunks, then render frame chunks from the bake",
  settings: [
    { key: "blendfile", type: "string", required: true, subtype: "file_path", visible: "web",
      description: "The .blend; its oceans are baked into //ocean_bake/ beside it" },
    { key: "frames", type: "string", required: true, default: "1-24", visible: "submission",
      description: "Frame range A-B inside the scene's range" },
    { key: "chunk_size", type: "int32", default: 8, visible: "submission",
      description: "Frames per render task" },
    { key: "bake_chunks", type: "int32", default: 2, visible: "submission",
      description: "Bake tasks the frame range is split into" },
    { key: "render_output_path", type: "string", subtype: "dir_path", required: true,
      visible: "submission", description: "Where the rendered frames go" },
  ],
};

function ocean(args) {
  return author.Command("exec", { exe: "{blender}", args: ["-b", "-c", "ocean_gerstner"].concat(args) });
}

function compileJob(job) {
  const s = job.settings;
  const bakes = [];
  for (let i = 1; i <= s.bake_chunks; i++) {
    const task = author.Task(`bake-${i}`, "misc");
    task.addCommand(ocean(["bake", "--blend", s.blendfile, "--frames", s.frames,
                           "--chunk", `${i}/${s.bake_chunks}`]));
    job.addTask(task);
    bakes.push(task);
  }
  for (const chunk of frameChunker(s.frames, s.chunk_size)) {
    const task = author.Task(`render-${chunk}`, "blender");
    task.addCommand(ocean(["render", "--blend", s.blendfile, "--baked", "--frames", chunk,
                           "--out", s.render_output_path]));
    for (const bake of bakes) task.addDependency(bake);
    job.addTask(task);
  }
}
