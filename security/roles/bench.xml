<!-- Role 'bench': the lab bench, every component composed in one process (one participant,
     so one identity): it may write and read every Lamina topic. A split run (`lamina run
     --only NAME`) uses the component's own role instead. -->
<allow_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <publish><topics><topic>lamina/*</topic></topics></publish>
      <subscribe><topics><topic>lamina/*</topic></topics></subscribe>
</allow_rule>
