within ;
package Cosim "0-D (lumped) models coupled to the 1-D blood-flow solver of cosim"
  annotation(Documentation(info="<html><p>
The single place where the 0-D equations of cosim are written. Units are SI
throughout (Pa, m3, s, kg); the package does not depend on the Modelica
Standard Library. FMUs are built from these sources with <code>cosim build-fmus</code>.
Reference: Wu, Liu, Fainman, Wang, <i>A Data Analysis Study On Human Liver
Blood Circulation</i>, sections 'Coupling an RCR circuit' and 'Modeling a liver',
read with the project's notes (ERRATA items 8-13).
</p></html>"));
end Cosim;
