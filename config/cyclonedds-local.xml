<?xml version="1.0" encoding="UTF-8" ?>
<!-- Loopback-only Cyclone DDS configuration for every participant of the press cell, its tests and
     demos. Unicast discovery with localhost peers; no multicast, no shared memory (iceoryx hangs
     without RouDi). The domain id comes from the program (press-cell picks a fresh one per run). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65500B</MaxMessageSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>48</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="localhost"/>
      </Peers>
    </Discovery>
    <Internal>
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
    </Internal>
    <Tracing>
      <Verbosity>warning</Verbosity>
      <OutputFile>stderr</OutputFile>
    </Tracing>
  </Domain>
</CycloneDDS>
