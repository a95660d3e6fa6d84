<?xml version="1.0"?>
<!-- A link element that is never closed: not XML. -->
<robot name="malformed">
  <link name="base_link">
</robot>
