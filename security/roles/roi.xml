<!-- Role 'roi': the roi component: the bone surface and the filtered volume in the box (components/roi). Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/roi/mesh</topic>
          <topic>lamina/roi/filtered/info</topic>
          <topic>lamina/roi/filtered/chunks</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/volume/info</topic>
          <topic>lamina/volume/chunks</topic>
          <topic>lamina/roi/box</topic>
      </topics></subscribe>
</allow_rule>
