<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus endpoint profiles, shared by every transport file of this directory (chorus-udp.xml,
     chorus-shm-udp.xml, chorus-discovery-client.xml, chorus-statistics.xml hold only their
     transport and the participant profile "chorus.participant"). chorus loads this file first,
     then the --profiles file: from beside the --profiles file when it is here, else from the
     default profiles directory (docs/deployment.md, "QoS profiles"). Endpoint profiles are
     picked by name: chorus.<topic>.<role>. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <!-- TransitionBatch, flow mode "lossless": reliable, KEEP_ALL with a bounded history,
             so write() blocks until the slowest matched learner has acknowledged. -->
        <data_writer profile_name="chorus.transitions.lossless.writer">
            <topic>
                <historyQos><kind>KEEP_ALL</kind></historyQos>
                <resourceLimitsQos>
                    <max_samples>64</max_samples>
                    <max_instances>1</max_instances>
                    <max_samples_per_instance>64</max_samples_per_instance>
                    <allocated_samples>64</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability>
                    <kind>RELIABLE</kind>
                    <max_blocking_time><sec>1</sec></max_blocking_time>
                </reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <times>
                <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
            </times>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_writer>
        <data_reader profile_name="chorus.transitions.lossless.reader">
            <topic>
                <historyQos><kind>KEEP_ALL</kind></historyQos>
                <resourceLimitsQos>
                    <max_samples>64</max_samples>
                    <max_instances>1</max_instances>
                    <max_samples_per_instance>64</max_samples_per_instance>
                    <allocated_samples>64</allocated_samples>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <!-- Acknowledge a heartbeat at once (Fast DDS waits 5 ms by default): the writer's
                 bounded history is freed only by acknowledgments, so that delay capped the
                 lossless throughput (chorus-bench transport: +30% at batch 64). -->
            <times>
                <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
            </times>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_reader>

        <!-- TransitionBatch, flow mode "realtime": best effort, the actor never blocks; a learner
             that falls behind loses samples and sees the sequence gap. -->
        <data_writer profile_name="chorus.transitions.realtime.writer">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
            </topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_writer>
        <data_reader profile_name="chorus.transitions.realtime.reader">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
            </topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_reader>

        <!-- EnvSpec and EndOfStream: reliable, TRANSIENT_LOCAL, one instance per actor. -->
        <data_writer profile_name="chorus.latched.writer">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>64</max_samples>
                    <max_instances>64</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
            </qos>
            <!-- Repairs a lost sample within 0.1 s (Fast DDS's default heartbeat, 3 s, let an
                 EndOfStream miss the actor's 10 s acknowledgement wait under 10% packet loss). -->
            <times>
                <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
            </times>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_writer>
        <data_reader profile_name="chorus.latched.reader">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>64</max_samples>
                    <max_instances>64</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_reader>

        <!-- PolicyParams: keyed by task and actor, reliable, TRANSIENT_LOCAL, KEEP_LAST 1 per instance,
             OWNERSHIP EXCLUSIVE (a reader gets only the strongest live learner's: hot standby);
             max_instances raised above Fast DDS's default of 10. -->
        <data_writer profile_name="chorus.params.writer">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>256</max_samples>
                    <max_instances>256</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <ownership><kind>EXCLUSIVE</kind></ownership>
                <!-- chorus-learner --ownership-strength sets it per learner -->
                <ownershipStrength><value>0</value></ownershipStrength>
            </qos>
            <times>
                <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
            </times>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_writer>
        <!-- Depth 8, not 1: with Fast DDS 2.9 exclusive ownership, a KEEP_LAST 1 reader stopped
             delivering the owner's samples once a weaker writer (a hot standby) wrote the same
             instance (6 samples taken, then none; the actor stalled on --max-lag). The actor takes
             every waiting sample, so the depth changes nothing else. -->
        <data_reader profile_name="chorus.params.reader">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>2048</max_samples>
                    <max_instances>256</max_instances>
                    <max_samples_per_instance>8</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>RELIABLE</kind></reliability>
                <durability><kind>TRANSIENT_LOCAL</kind></durability>
                <ownership><kind>EXCLUSIVE</kind></ownership>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_reader>

        <!-- LearnerStatus and ActorStatus: ~1 Hz, keyed, latest value only, never blocking. -->
        <data_writer profile_name="chorus.status.writer">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>256</max_samples>
                    <max_instances>256</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_writer>
        <data_reader profile_name="chorus.status.reader">
            <topic>
                <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
                <resourceLimitsQos>
                    <max_samples>256</max_samples>
                    <max_instances>256</max_instances>
                    <max_samples_per_instance>1</max_samples_per_instance>
                </resourceLimitsQos>
            </topic>
            <qos>
                <reliability><kind>BEST_EFFORT</kind></reliability>
                <durability><kind>VOLATILE</kind></durability>
            </qos>
            <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
        </data_reader>
    </profiles>
</dds>
