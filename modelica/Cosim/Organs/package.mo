within Cosim;
package Organs "Lumped organ models"
end Organs;
