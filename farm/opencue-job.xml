<?xml version="1.0"?>
<!DOCTYPE spec PUBLIC "SPI Cue Specification Language" "http://localhost:8080/spcue/dtd/cjsl-1.15.dtd">
<!--
  A two-step bubble-render job for OpenCue (its job specification, cjsl 1.15, the DTD released
  cuebots up to 1.19 serve and pyoutline writes): the simulate
  layer runs once (frame N needs frame N-1), then the render layer runs chunks of 8 frames from
  its files on any host that sees the output folder. Each frame prints a FRAME line, a command
  exits 0 only when each of its frames is on disk, and a retried chunk skips the frames it finds
  whole (the output folder's manifest.json).

  Fill in @BUBBLE_RENDER@ (the command, e.g. the checkout's .venv/bin/bubble-render), @SCENE@
  (the scene file), @OUTPUT@ (the shared output folder) and @FRAMES@ (1-48), then submit:
      sed -e 's#@BUBBLE_RENDER@#/opt/bubble-render/.venv/bin/bubble-render#' \
          -e 's#@SCENE@#/show/bubbles.yaml#' -e 's#@OUTPUT@#/show/renders/bubbles#' \
          -e 's#@FRAMES@#1-48#' farm/opencue-job.xml > job.xml
      python -c "import opencue; opencue.api.launchSpec(open('job.xml').read())"
  OpenCue replaces #FRAMESPEC# with each chunk's frames, its step kept (1-15x2 of 1-20x2).
-->
<spec>
  <facility>local</facility>
  <show>bubbles</show>
  <shot>bubbles</shot>
  <user>render</user>
  <job name="bubble_render">
    <paused>false</paused>
    <maxretries>2</maxretries>
    <autoeat>false</autoeat>
    <layers>
      <layer name="simulate" type="Render">
        <cmd>@BUBBLE_RENDER@ @SCENE@ --stage sim --out @OUTPUT@</cmd>
        <range>1</range>
        <chunk>1</chunk>
        <cores>1</cores>
        <services>
          <service>shell</service>
        </services>
      </layer>
      <layer name="render" type="Render">
        <cmd>@BUBBLE_RENDER@ @SCENE@ --stage render --frames #FRAMESPEC# --out @OUTPUT@</cmd>
        <range>@FRAMES@</range>
        <chunk>8</chunk>
        <cores>2</cores>
        <services>
          <service>shell</service>
        </services>
      </layer>
    </layers>
  </job>
  <depends>
    <depend type="LAYER_ON_LAYER" anyframe="true">
      <depjob>bubble_render</depjob>
      <deplayer>render</deplayer>
      <onjob>bubble_render</onjob>
      <onlayer>simulate</onlayer>
    </depend>
  </depends>
</spec>
