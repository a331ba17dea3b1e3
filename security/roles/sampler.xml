<!-- Role 'sampler': the sampler component: surface pairs from the filtered volume (components/sampler). Wrapped into a signed grant by scripts/security. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics>
          <topic>lamina/sampler/pairs</topic>
          <topic>lamina/system/heartbeat</topic>
      </topics></publish>
      <subscribe><topics>
          <topic>lamina/roi/box</topic>
          <topic>lamina/roi/filtered/info</topic>
          <topic>lamina/roi/filtered/chunks</topic>
      </topics></subscribe>
</allow_rule>
