# Open Job Description job: bake the oceans of a .blend in chunks, then render its frames in
# chunks from the bake (the oceans play their OpenEXR sequences with Blender-native nodes).
#   openjd check farm/ocean_bake_render.yaml
#   openjd run farm/ocean_bake_render.yaml -p BlendFile=/abs/scene.blend -p Frames=1-48 \
#       -p ChunkSize=8 -p BakeChunks=4 -p OutputDir=/abs/out
specificationVersion: jobtemplate-2023-09
extensions:
- TASK_CHUNKING
name: Ocean bake and render
parameterDefinitions:
- name: BlendFile
  type: PATH
  objectType: FILE
  dataFlow: IN
  description: The .blend; its oceans are baked into //ocean_bake/ beside it.
- name: Frames
  type: STRING
  default: "1-24"
  description: Frame range A-B, inside the scene's range.
- name: ChunkSize
  type: INT
  default: 8
  minValue: 1
  description: Frames per render task.
- name: BakeChunks
  type: INT
  default: 2
  minValue: 1
  maxValue: 64
  description: Bake tasks the frame range is split into.
- name: OutputDir
  type: PATH
  objectType: DIRECTORY
  dataFlow: OUT
  description: Where the rendered frames go.
- name: Command
  type: STRING
  default: python -m ocean_gerstner
  description: >-
    How to start the add-on's CLI on a worker: 'python -m ocean_gerstner' (the bpy wheel) or
    'blender -b -c ocean_gerstner' (a Blender 4.2+ with the extension installed).
- name: RenderArgs
  type: STRING
  default: ""
  description: Extra render arguments, e.g. '--engine CYCLES --samples 64 --format EXR'.
steps:
- name: Bake
  parameterSpace:
    taskParameterDefinitions:
    - name: Chunk
      type: INT
      range: "1-{{Param.BakeChunks}}"
  script:
    actions:
      onRun:
        command: bash
        args:
        - -c
        - >-
          exec {{Param.Command}} bake --blend '{{Param.BlendFile}}' --frames '{{Param.Frames}}'
          --chunk '{{Task.Param.Chunk}}/{{Param.BakeChunks}}'
- name: Render
  dependencies:
  - dependsOn: Bake
  parameterSpace:
    taskParameterDefinitions:
    - name: Frames
      type: CHUNK[INT]
      range: "{{Param.Frames}}"
      chunks:
        defaultTaskCount: "{{Param.ChunkSize}}"
        rangeConstraint: CONTIGUOUS
  script:
    actions:
      onRun:
        command: bash
        args:
        - -c
        - >-
          exec {{Param.Command}} render --blend '{{Param.BlendFile}}' --baked
          --frames '{{Task.Param.Frames}}' --out '{{Param.OutputDir}}' {{Param.RenderArgs}}
