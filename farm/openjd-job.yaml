# A two-step bubble-render job in Open Job Description (Deadline Cloud and other OpenJD
# runtimes): Simulate runs once (frame N needs frame N-1), then Render runs chunks of frames
# from its files, on any number of hosts that see OutputDir. Every step prints one
# `openjd_progress:` line per frame, exits 0 only when each of its frames is on disk, and skips
# the frames a retry finds whole already (the output folder's manifest.json).
#
#   openjd run farm/openjd-job.yaml --step Render -p SceneFile=/show/bubbles.yaml \
#       -p OutputDir=/show/renders/bubbles -p Frames=1-48 -p FramesPerTask=8
specificationVersion: jobtemplate-2023-09
extensions: [TASK_CHUNKING]
name: "bubble-render {{RawParam.SceneFile}}"
parameterDefinitions:
  - name: SceneFile
    type: PATH
    objectType: FILE
    dataFlow: IN
    description: The scene file (YAML); its plate and environment images beside it.
  - name: OutputDir
    type: PATH
    objectType: DIRECTORY
    dataFlow: OUT
    description: The output folder (output.directory), shared by every host of the job.
  - name: Frames
    type: STRING
    default: "1-48"
    description: The frames to render (1-48, 1-48:2, 5,7,9), within the scene's frames.count.
  - name: FramesPerTask
    type: INT
    default: 8
    minValue: 1
    description: Frames a Render task renders (one Mitsuba scene serves them all).
  - name: BubbleRender
    type: STRING
    default: bubble-render
    description: The command, e.g. the checkout's .venv/bin/bubble-render.
steps:
  - name: Simulate
    script:
      actions:
        onRun:
          command: "{{Param.BubbleRender}}"
          args:
            - "{{Param.SceneFile}}"
            - "--stage"
            - "sim"
            - "--out"
            - "{{Param.OutputDir}}"
            - "--progress"
            - "openjd"
  - name: Render
    dependencies:
      - dependsOn: Simulate
    parameterSpace:
      taskParameterDefinitions:
        - name: Frame
          type: CHUNK[INT]
          range: "{{Param.Frames}}"
          chunks:
            defaultTaskCount: "{{Param.FramesPerTask}}"
            rangeConstraint: NONCONTIGUOUS
    script:
      actions:
        onRun:
          command: "{{Param.BubbleRender}}"
          args:
            - "{{Param.SceneFile}}"
            - "--stage"
            - "render"
            - "--frames"
            - "{{Task.Param.Frame}}"
            - "--out"
            - "{{Param.OutputDir}}"
            - "--progress"
            - "openjd"
