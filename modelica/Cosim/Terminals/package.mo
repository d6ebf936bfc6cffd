within Cosim;
package Terminals "Lumped outflow terminals of a 1-D vessel"
end Terminals;
